// Ground models: flat, ESRI ASCII grid; ray marching with bisection refinement.
#include "kestrel/gis/elevation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

std::optional<LatLonAlt> GroundModel::intersect(const LatLonAlt& origin, const Ned& dir, double max_range_m) const {
  if (!is_valid(origin)) return std::nullopt;
  const double n = std::sqrt(dir.n_m * dir.n_m + dir.e_m * dir.e_m + dir.d_m * dir.d_m);
  if (!(n > 0) || !std::isfinite(n)) return std::nullopt;
  const Ned u{dir.n_m / n, dir.e_m / n, dir.d_m / n};
  const LocalFrame frame(origin);
  auto above = [&](double t, LatLonAlt& p) -> std::optional<double> {
    p = frame.to_geodetic(Ned{u.n_m * t, u.e_m * t, u.d_m * t});
    auto h = height_m(p.lat_deg, p.lon_deg);
    if (!h) return std::nullopt;
    return p.alt_m - *h;
  };
  LatLonAlt p;
  auto h0 = above(0, p);
  if (!h0 || *h0 < 0) return std::nullopt;
  const double step = std::max(0.1, ray_step_m());
  double t_prev = 0, a_prev = *h0;
  for (double t = step;; t += step) {
    if (t > max_range_m) t = max_range_m;
    auto a = above(t, p);
    if (!a) return std::nullopt;
    if (*a <= 0) {
      double lo = t_prev, hi = t, alo = a_prev, ahi = *a;
      for (int i = 0; i < 60 && hi - lo > 1e-3; ++i) {
        double mid = alo / (alo - ahi);
        double tm = lo + std::clamp(mid, 0.05, 0.95) * (hi - lo);
        auto am = above(tm, p);
        if (!am) return std::nullopt;
        if (*am > 0) { lo = tm; alo = *am; } else { hi = tm; ahi = *am; }
      }
      above(hi, p);
      auto h = height_m(p.lat_deg, p.lon_deg);
      if (h) p.alt_m = *h;
      return p;
    }
    if (t >= max_range_m) return std::nullopt;
    t_prev = t;
    a_prev = *a;
  }
}

ElevationGrid ElevationGrid::parse_esri_ascii(const std::string& text, const std::string& source, GridCrs crs) {
  std::istringstream in(text);
  ElevationGrid g;
  g.crs_ = crs;
  double xll = 0, yll = 0;
  bool centre_x = false, centre_y = false;
  int seen = 0;
  std::string line;
  int lineno = 0;
  std::streampos data_start = 0;
  auto fail = [&](const std::string& what) -> void { throw GisError(source + ":" + std::to_string(lineno) + ": " + what); };
  bool have_cols = false, have_rows = false, have_x = false, have_y = false, have_cell = false;
  while (true) {
    data_start = in.tellg();
    if (!std::getline(in, line)) break;
    ++lineno;
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key)) continue;
    std::string k = key;
    std::transform(k.begin(), k.end(), k.begin(), [](unsigned char c) { return std::tolower(c); });
    if (!std::isalpha(static_cast<unsigned char>(k[0]))) { in.clear(); in.seekg(data_start); --lineno; break; }
    double v = 0;
    if (!(ls >> v) || !std::isfinite(v)) fail("header " + key + ": expected a number");
    const bool count = k == "ncols" || k == "nrows";
    if (count && !(v >= 2 && v <= 1e8 && v == std::floor(v))) fail("header " + key + ": expected a whole number from 2 to 1e8");
    if (k == "ncols") { g.ncols_ = static_cast<int>(v); have_cols = true; }
    else if (k == "nrows") { g.nrows_ = static_cast<int>(v); have_rows = true; }
    else if (k == "xllcorner" || k == "xllcenter") { xll = v; centre_x = k == "xllcenter"; have_x = true; }
    else if (k == "yllcorner" || k == "yllcenter") { yll = v; centre_y = k == "yllcenter"; have_y = true; }
    else if (k == "cellsize") { g.cell_ = v; have_cell = true; }
    else if (k == "nodata_value") { g.nodata_ = v; g.has_nodata_ = true; }
    else fail("unknown header key " + key);
    ++seen;
  }
  if (!have_cols || !have_rows || !have_x || !have_y || !have_cell)
    fail("header needs ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter and cellsize");
  if (g.ncols_ < 2 || g.nrows_ < 2 || static_cast<double>(g.ncols_) * g.nrows_ > 1e8)
    fail("grid size must be at least 2x2 and at most 1e8 cells");
  if (!(g.cell_ > 0)) fail("cellsize must be positive");
  // Every value takes at least two characters (a digit and a separator): a header that claims more
  // cells than the text can hold is refused before anything is allocated for them.
  const auto here = in.tellg();
  const double left = here < 0 ? 0.0 : static_cast<double>(text.size()) - static_cast<double>(here);
  if (static_cast<double>(g.ncols_) * g.nrows_ * 2 > left + 1)
    fail("header claims " + std::to_string(g.ncols_) + " x " + std::to_string(g.nrows_) + " values, the file holds at most " +
         std::to_string(static_cast<long long>((left + 1) / 2)) + " (two characters a value)");
  g.x0_ = centre_x ? xll : xll + g.cell_ / 2;
  g.y0_ = centre_y ? yll : yll + g.cell_ / 2;
  g.z_.assign(static_cast<size_t>(g.ncols_) * g.nrows_, 0.f);
  for (int r = 0; r < g.nrows_; ++r) {
    const int row = g.nrows_ - 1 - r;  // file rows run north to south
    for (int c = 0; c < g.ncols_; ++c) {
      double v = 0;
      if (!(in >> v)) {
        lineno += r + 1;
        fail("expected " + std::to_string(g.ncols_ * g.nrows_) + " values, data ended at row " + std::to_string(r + 1));
      }
      if (!(g.has_nodata_ && v == g.nodata_) && (!std::isfinite(v) || std::abs(v) > 1e6)) {
        lineno += r + 1;
        fail("value " + std::to_string(v) + " at row " + std::to_string(r + 1) + ": expected a finite height in metres");
      }
      g.z_[static_cast<size_t>(row) * g.ncols_ + c] = static_cast<float>(v);
    }
  }
  g.step_m_ = crs.utm_zone ? g.cell_ / 2 : g.cell_ * 111320.0 * 0.5 * 0.5;
  g.step_m_ = std::max(0.5, g.step_m_);
  (void)seen;
  return g;
}

ElevationGrid ElevationGrid::load_esri_ascii(const std::string& path, GridCrs crs) {
  std::ifstream in(path);
  if (!in) throw GisError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_esri_ascii(ss.str(), path, crs);
}

std::optional<double> ElevationGrid::height_m(double lat, double lon) const {
  double x = lon, y = lat;
  if (crs_.utm_zone) {
    try {
      Utm u = to_utm({lat, lon, 0}, crs_.utm_zone);
      x = u.easting_m;
      y = u.northing_m;
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  double fx = (x - x0_) / cell_, fy = (y - y0_) / cell_;
  constexpr double kEps = 1e-9;  // cell centres on the border, up to rounding
  if (!(fx >= -kEps) || !(fy >= -kEps) || fx > ncols_ - 1 + kEps || fy > nrows_ - 1 + kEps) return std::nullopt;
  fx = std::clamp(fx, 0.0, ncols_ - 1.0);
  fy = std::clamp(fy, 0.0, nrows_ - 1.0);
  const int ix = std::min(static_cast<int>(fx), ncols_ - 2), iy = std::min(static_cast<int>(fy), nrows_ - 2);
  const double tx = fx - ix, ty = fy - iy;
  auto z = [&](int c, int r) { return static_cast<double>(z_[static_cast<size_t>(r) * ncols_ + c]); };
  const double z00 = z(ix, iy), z10 = z(ix + 1, iy), z01 = z(ix, iy + 1), z11 = z(ix + 1, iy + 1);
  const double nd = static_cast<float>(nodata_);  // the cells hold floats: compare like with like
  if (has_nodata_ && (z00 == nd || z10 == nd || z01 == nd || z11 == nd)) return std::nullopt;
  return (z00 * (1 - tx) + z10 * tx) * (1 - ty) + (z01 * (1 - tx) + z11 * tx) * ty;
}

}  // namespace kestrel::gis
