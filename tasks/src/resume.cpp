// Resuming a mission that ended early (see resume.hpp).
#include "kestrel/tasks/resume.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/input_error.hpp"
#include "kestrel/kernel/home_frame.hpp"

namespace kestrel::tasks {

namespace {

using json = nlohmann::json;

/// Projection of p on segment a-b: (distance, fraction in [0,1]).
std::pair<double, double> project(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return {(a + ab * t - p).norm(), t};
}

double round_to(double v, double unit) { return std::round(v / unit) * unit + 0.0; }

json en_json(const Eigen::Vector2d& p) { return {round_to(p.x(), 0.01), round_to(p.y(), 0.01)}; }

/// Reads resume.json's values, naming the key that is wrong.
struct Reader {
  const std::string& file;
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw core::InputError(file, "\"" + key + "\": expected " + what + " (a resume.json written by kestrel mission run)");
  }
  const json& at(const json& j, const std::string& key) const {
    if (!j.is_object() || !j.contains(key)) fail(key, "the key");
    return j[key];
  }
  double number(const json& j, const std::string& key) const {
    const json& v = at(j, key);
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(key, "a finite number");
    return v.get<double>();
  }
  Eigen::VectorXd vec(const json& v, const std::string& key, int n) const {
    if (!v.is_array() || static_cast<int>(v.size()) != n) fail(key, "arrays of " + std::to_string(n) + " numbers");
    Eigen::VectorXd out(n);
    for (int i = 0; i < n; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>())) fail(key, "finite numbers");
      out[i] = v[i].get<double>();
    }
    return out;
  }
  std::vector<Eigen::Vector2d> points2(const json& v, const std::string& key) const {
    if (!v.is_array()) fail(key, "an array of [x, y] points");
    std::vector<Eigen::Vector2d> out;
    for (const auto& p : v) out.emplace_back(vec(p, key, 2));
    return out;
  }
};

}  // namespace

PathProgress progress_along(const std::vector<Eigen::Vector2d>& path, const std::vector<Eigen::Vector2d>& track,
                            double tolerance_m) {
  PathProgress at;
  if (path.size() < 2) return at;
  for (const auto& p : track) {
    double best = tolerance_m;
    std::optional<PathProgress> found;
    for (std::size_t k = at.segment; k < std::min(at.segment + 4, path.size() - 1); ++k) {
      const auto [d, t] = project(path[k], path[k + 1], p);
      if (d <= best && (k > at.segment || t >= at.fraction)) best = d, found = PathProgress{k, t};
    }
    if (found) at = *found;
  }
  return at;
}

ResumeState resume_state(const MissionConfig& c, const MissionResult& r, const ResumeState* earlier) {
  ResumeState s;
  s.mission = earlier ? earlier->mission : c;
  s.mission.home = r.home;
  s.mission.faults.clear();
  s.mission.earlier_scans_en.clear();
  s.mission.swath_m = r.swath_width_m;
  s.runs = earlier ? earlier->runs + 1 : 1;
  // The path of the whole mission: the earlier state's, or this run's.
  if (earlier) {
    s.path_enu_m = earlier->path_enu_m;
  } else if (!c.path_enu_m.empty()) {
    s.path_enu_m = c.path_enu_m;
  } else {
    for (const auto& p : r.scan_path_en) s.path_enu_m.emplace_back(p.x(), p.y(), c.alt_m);
  }
  std::vector<Eigen::Vector2d> track;
  for (const auto& ts : r.telemetry)
    if (ts.mode == "scan") track.push_back(kernel::HomeFrame::en_of_ned(ts.pos_ned_m));
  if (earlier) s.scanned_en = earlier->scanned_en;
  if (!track.empty()) s.scanned_en.push_back(track);
  // This run flew path_left(earlier) (which starts before where the earlier stopped): progress is
  // measured along the whole path, from where the earlier run got to.
  std::vector<Eigen::Vector2d> path_en;
  for (const auto& p : s.path_enu_m) path_en.push_back(p.head<2>());
  PathProgress from = earlier ? earlier->progress : PathProgress{};
  if (earlier && from.segment < path_en.size()) {
    // Only this run's samples; start the search a segment back so the overlap is found.
    PathProgress local = progress_along(
        std::vector<Eigen::Vector2d>(path_en.begin() + static_cast<long>(from.segment), path_en.end()), track);
    local.segment += from.segment;
    s.progress = (local.segment > from.segment || (local.segment == from.segment && local.fraction > from.fraction))
                     ? local
                     : from;
  } else {
    s.progress = progress_along(path_en, track);
  }
  // Scanned to the end: the chart went from scan to its normal return.
  bool scanned_all = false;
  for (std::size_t i = 0; i + 1 < r.modes_visited.size(); ++i)
    if (r.modes_visited[i] == "scan" && r.modes_visited[i + 1] == "return") scanned_all = true;
  s.complete = (earlier && earlier->complete) || scanned_all;
  if (s.complete && path_en.size() >= 2) s.progress = {path_en.size() - 2, 1.0};
  return s;
}

std::vector<Eigen::Vector3d> path_left(const ResumeState& s, double back_m) {
  const auto& p = s.path_enu_m;
  if (p.size() < 2 || s.complete) return {};
  std::size_t k = std::min(s.progress.segment, p.size() - 2);
  // Walk back `back_m` along the path from where scanning stopped.
  Eigen::Vector3d at = p[k] + (p[k + 1] - p[k]) * s.progress.fraction;
  double left = back_m;
  while (left > 0) {
    const double d = (at - p[k]).norm();
    if (d >= left) {
      at += (p[k] - at).normalized() * left;
      break;
    }
    left -= d;
    at = p[k];
    if (k == 0) break;
    --k;
  }
  std::vector<Eigen::Vector3d> out{at};
  for (std::size_t i = k + 1; i < p.size(); ++i)
    if ((p[i] - out.back()).norm() > 1e-6) out.push_back(p[i]);
  return out;
}

MissionConfig resume_config(const ResumeState& s, const std::string& source) {
  MissionConfig c = s.mission;
  c.path_enu_m = path_left(s);
  if (c.path_enu_m.size() < 2)
    throw core::InputError(source, "nothing left to fly: the mission's scan path was flown to its end");
  c.earlier_scans_en = s.scanned_en;
  return c;
}

void write_resume_json(const ResumeState& s, const std::filesystem::path& file) {
  const MissionConfig& m = s.mission;
  json j;
  j["version"] = 1;
  j["runs"] = s.runs;
  j["complete"] = s.complete;
  j["home"] = {m.home->lat_deg, m.home->lon_deg};
  j["area"]["source"] = m.area.source;
  j["area"]["polygon"] = json::array();
  for (const auto& v : m.area.vertices) j["area"]["polygon"].push_back({v.lat_deg, v.lon_deg});
  j["alt_m"] = m.alt_m;
  j["scan_speed_mps"] = m.scan_speed_mps;
  j["transit_speed_mps"] = m.transit_speed_mps;
  j["fov_across_deg"] = m.camera.fov_across_deg;
  j["overlap"] = m.camera.overlap;
  j["swath_m"] = m.swath_m;
  j["path_kind"] = m.path_kind;
  j["path_enu_m"] = json::array();
  for (const auto& p : s.path_enu_m) j["path_enu_m"].push_back({round_to(p.x(), 0.001), round_to(p.y(), 0.001), round_to(p.z(), 0.001)});
  j["progress"] = {{"segment", s.progress.segment}, {"fraction", s.progress.fraction}};
  j["fence"]["max_alt_m"] = m.geofence.enabled() ? m.geofence.max_alt_m() : 0.0;
  j["fence"]["zones"] = json::array();
  for (const auto& z : m.geofence.zones()) {
    json zj{{"inclusion", z.inclusion}};
    if (z.is_circle()) {
      zj["center_ne_m"] = {z.center_ne_m.x(), z.center_ne_m.y()};
      zj["radius_m"] = z.radius_m;
    } else {
      for (const auto& v : z.polygon_ne_m) zj["polygon_ne_m"].push_back({v.x(), v.y()});
    }
    j["fence"]["zones"].push_back(zj);
  }
  j["rally_en_m"] = json::array();
  for (const auto& p : m.rally_en_m) j["rally_en_m"].push_back({p.x(), p.y()});
  j["scanned_en"] = json::array();
  for (const auto& t : s.scanned_en) {
    json tj = json::array();
    for (const auto& p : t) tj.push_back(en_json(p));
    j["scanned_en"].push_back(tj);
  }
  core::write_file_atomic(file, j.dump() + "\n");
}

ResumeState read_resume_json(const std::filesystem::path& file) {
  const std::string name = file.string();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw core::InputError(name, "cannot open it (expected the resume.json of an earlier run)");
  std::stringstream text;
  text << in.rdbuf();
  json j;
  try {
    j = json::parse(text.str());
  } catch (const json::parse_error& e) {
    throw core::InputError(name, std::string("invalid JSON: ") + e.what());
  }
  Reader rd{name};
  if (rd.number(j, "version") != 1) rd.fail("version", "1");
  ResumeState s;
  MissionConfig& m = s.mission;
  s.runs = static_cast<int>(rd.number(j, "runs"));
  if (!rd.at(j, "complete").is_boolean()) rd.fail("complete", "true or false");
  s.complete = j["complete"].get<bool>();
  const auto home = rd.vec(rd.at(j, "home"), "home", 2);
  m.home = gis::LatLonAlt{home[0], home[1], 0};
  if (!gis::is_valid(*m.home)) rd.fail("home", "a latitude and a longitude");
  const json& area = rd.at(j, "area");
  if (!rd.at(area, "source").is_string()) rd.fail("source", "a string");
  m.area = Area{};
  m.area.source = area["source"].get<std::string>();
  for (const auto& v : rd.points2(rd.at(area, "polygon"), "polygon")) m.area.vertices.push_back({v.x(), v.y(), 0});
  m.alt_m = rd.number(j, "alt_m");
  m.scan_speed_mps = rd.number(j, "scan_speed_mps");
  m.transit_speed_mps = rd.number(j, "transit_speed_mps");
  m.camera.fov_across_deg = rd.number(j, "fov_across_deg");
  m.camera.overlap = rd.number(j, "overlap");
  m.swath_m = rd.number(j, "swath_m");
  if (!rd.at(j, "path_kind").is_string()) rd.fail("path_kind", "a string");
  m.path_kind = j["path_kind"].get<std::string>();
  const json& path = rd.at(j, "path_enu_m");
  if (!path.is_array() || path.size() < 2) rd.fail("path_enu_m", "at least two [east, north, up] points");
  for (const auto& p : path) s.path_enu_m.emplace_back(rd.vec(p, "path_enu_m", 3));
  const json& prog = rd.at(j, "progress");
  const double seg = rd.number(prog, "segment"), frac = rd.number(prog, "fraction");
  if (seg < 0 || seg + 1 >= static_cast<double>(s.path_enu_m.size()) || frac < 0 || frac > 1)
    rd.fail("progress", "a segment of path_enu_m and a fraction in [0, 1]");
  s.progress = {static_cast<std::size_t>(seg), frac};
  const json& fence = rd.at(j, "fence");
  std::vector<kernel::GeofenceZone> zones;
  const json& zj = rd.at(fence, "zones");
  if (!zj.is_array()) rd.fail("zones", "an array");
  for (const auto& z : zj) {
    kernel::GeofenceZone zone;
    if (!rd.at(z, "inclusion").is_boolean()) rd.fail("inclusion", "true or false");
    zone.inclusion = z["inclusion"].get<bool>();
    if (z.contains("polygon_ne_m")) {
      zone.polygon_ne_m = rd.points2(z["polygon_ne_m"], "polygon_ne_m");
    } else {
      zone.center_ne_m = rd.vec(rd.at(z, "center_ne_m"), "center_ne_m", 2);
      zone.radius_m = rd.number(z, "radius_m");
    }
    zones.push_back(std::move(zone));
  }
  try {
    if (!zones.empty()) m.geofence = kernel::Geofence(std::move(zones), rd.number(fence, "max_alt_m"));
  } catch (const std::invalid_argument& e) {
    rd.fail("fence", std::string("valid zones (") + e.what() + ")");
  }
  m.rally_en_m = rd.points2(rd.at(j, "rally_en_m"), "rally_en_m");
  const json& scans = rd.at(j, "scanned_en");
  if (!scans.is_array()) rd.fail("scanned_en", "an array of tracks");
  for (const auto& t : scans) s.scanned_en.push_back(rd.points2(t, "scanned_en"));
  return s;
}

}  // namespace kestrel::tasks
