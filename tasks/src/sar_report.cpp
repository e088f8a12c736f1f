// Search-and-rescue outputs: telemetry lines with UTC, summary.json, the saliency map and the paths
// as GeoJSON and KML, and the report picture (OpenCV drawing). Every file is written whole.
#include "kestrel/tasks/sar_report.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/atomic_file.hpp"

namespace kestrel::tasks {

namespace {

using ojson = nlohmann::ordered_json;

double round_to(double v, double unit) { return std::round(v / unit) * unit; }

/// A UAV's flown track in WGS84 (the telemetry's positions).
std::vector<gis::LatLonAlt> track(const SarUav& u) {
  std::vector<gis::LatLonAlt> t;
  for (const auto& s : u.flight.telemetry) t.push_back(s.position);
  return t;
}

std::vector<gis::LatLonAlt> to_geo(const SarConfig& c, const std::vector<Eigen::Vector2d>& en) {
  const gis::LocalFrame f(c.scene.origin);
  std::vector<gis::LatLonAlt> g;
  for (const auto& p : en) g.push_back(f.to_geodetic(gis::Enu{p.x(), p.y(), 0}));
  return g;
}

ojson coords(const std::vector<gis::LatLonAlt>& pts, bool close, bool with_alt) {
  ojson a = ojson::array();
  for (const auto& p : pts)
    a.push_back(with_alt ? ojson{round_to(p.lon_deg, 1e-8), round_to(p.lat_deg, 1e-8), round_to(p.alt_m, 0.01)}
                         : ojson{round_to(p.lon_deg, 1e-8), round_to(p.lat_deg, 1e-8)});
  if (close && !pts.empty()) a.push_back(a.front());
  return a;
}

std::string kml_coords(const std::vector<gis::LatLonAlt>& pts, bool close) {
  std::string s;
  char one[96];
  for (size_t i = 0; i <= pts.size(); ++i) {
    if (i == pts.size() && !(close && !pts.empty())) break;
    const auto& p = pts[i % pts.size()];
    std::snprintf(one, sizeof one, "%.8f,%.8f,%.2f ", p.lon_deg, p.lat_deg, p.alt_m);
    s += one;
  }
  return s;
}

std::string kml_document(const std::string& name, const std::string& body) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n<name>" +
         name + "</name>\n" + body + "</Document>\n</kml>\n";
}

}  // namespace

std::string utc_iso8601(double unix_s) {
  const double whole = std::floor(unix_s);
  const std::time_t t = static_cast<std::time_t>(whole);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char out[64];
  const int ms = std::min(999, static_cast<int>(std::lround((unix_s - whole) * 1000)));
  std::snprintf(out, sizeof out, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return out;
}

std::string telemetry_header() { return "t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground"; }

std::string telemetry_line(const TelemetrySample& s, double utc_start_s) {
  char line[256];
  std::snprintf(line, sizeof line, "%.2f,%s,%.8f,%.8f,%.3f,%.3f,%.3f,%.3f,%.2f,%s,%d", s.t_s,
                utc_iso8601(utc_start_s + s.t_s).c_str(), s.position.lat_deg, s.position.lon_deg, s.position.alt_m + 0.0,
                s.vel_ned_mps.x() + 0.0, s.vel_ned_mps.y() + 0.0, s.vel_ned_mps.z() + 0.0, s.yaw_deg + 0.0,
                s.mode.c_str(), s.on_ground ? 1 : 0);
  return line;
}

void write_sar_summary_json(const SarResult& r, const SarConfig& c, const std::filesystem::path& file) {
  ojson j;
  j["complete"] = true;
  j["path_kind"] = "search_and_rescue";
  ojson area;
  area["source"] = c.mission.area.source;
  for (const auto& v : c.mission.area.vertices) area["polygon"].push_back({v.lat_deg, v.lon_deg});
  area["area_m2"] = round_to(polygon_area_m2(r.area_en), 0.1);
  j["area"] = area;
  j["scene"] = c.scene.source;
  j["chart"] = c.mission.chart.string();
  j["detector"] = c.detector;
  j["utc_start"] = utc_iso8601(c.utc_start_s);
  double path = 0, flight = 0, landing = 0;
  bool finished = true, landed = true;
  std::uint64_t violations = 0;
  ojson uavs = ojson::array(), viol = ojson::array();
  for (const auto& u : r.uavs) {
    const auto& f = u.flight;
    path += f.flown_length_m, flight = std::max(flight, f.flight_time_s), landing = std::max(landing, f.landing_error_m);
    finished = finished && f.finished, landed = landed && f.landed, violations += f.violation_count;
    for (const auto& v : f.violations) viol.push_back({{"uav", u.id}, {"rule", v.rule}, {"t_s", round_to(v.t_s, 0.001)}});
    uavs.push_back({{"id", u.id},
                    {"landed", f.finished && f.landed},
                    {"landing_error_m", round_to(f.landing_error_m, 0.001)},
                    {"flight_s", round_to(f.flight_time_s, 0.01)},
                    {"path_m", round_to(f.flown_length_m, 0.1)},
                    {"pad", {f.home.lat_deg, f.home.lon_deg}},
                    {"scan_alt_m", u.scan_alt_m},
                    {"speed_mps", u.speed_mps},
                    {"swath_m", round_to(u.swath_m, 0.01)},
                    {"line_spacing_m", round_to(u.line_spacing_m, 0.01)},
                    {"sweep_rate_m2ps", round_to(u.sweep_rate_m2ps, 0.1)},
                    {"part_area_m2", round_to(u.part_en.size() >= 3 ? polygon_area_m2(u.part_en) : 0.0, 0.1)},
                    {"scan_waypoints", f.scan_path_en.size()},
                    {"frames", u.frames},
                    {"detections", u.detections},
                    {"bodies_raised", u.bodies_raised},
                    {"coverage_of_part", round_to(f.coverage, 0.0001)},
                    {"modes_visited", f.modes_visited},
                    {"monitor_violation_count", f.violation_count}});
  }
  j["path_length_m"] = round_to(path, 0.1);
  j["flight_time_s"] = round_to(flight, 0.01);
  j["sim_time_s"] = round_to(r.sim_time_s, 0.01);
  j["finished"] = finished;
  j["landed"] = landed;
  j["landing_error_m"] = round_to(landing, 0.001);
  j["coverage"] = round_to(r.coverage, 0.0001);
  j["coverage_pct"] = round_to(100 * r.coverage, 0.01);
  j["uavs"] = uavs;
  j["bodies_found"] = r.bodies_found;
  j["bodies_in_scene"] = c.scene.bodies.size();
  j["false_positives"] = r.false_positives;
  j["recall"] = round_to(r.recall, 0.0001);
  j["precision"] = round_to(r.precision, 0.0001);
  j["mean_geolocation_error_m"] = round_to(r.mean_error_m, 0.001);
  j["missed"] = r.missed;
  j["separation"] = {{"min_m", round_to(std::isfinite(r.min_separation_m) ? r.min_separation_m : 0.0, 0.01)},
                     {"at_t_s", round_to(r.min_separation_t_s, 0.01)},
                     {"limit_m", c.min_separation_m},
                     {"violation_ticks", r.separation_violations}};
  j["events"] = r.events.size();
  j["monitor_violation_count"] = violations;
  j["monitor_violations"] = viol;
  core::write_file_atomic(file, j.dump(2) + "\n");
}

void write_saliency_files(const SarResult& r, const SarConfig& c, const std::filesystem::path& dir) {
  core::write_file_atomic(dir / "saliency.geojson", r.saliency_geojson);
  std::string body;
  char one[512];
  for (const auto& f : r.findings) {
    std::snprintf(one, sizeof one,
                  "<Placemark><name>%s %d</name><description>certainty %.2f, %s, first seen %.1f s by UAV %d</description>"
                  "<Point><coordinates>%.8f,%.8f,0</coordinates></Point></Placemark>\n",
                  f.class_name.c_str(), f.id, f.certainty, f.is_body ? "body" : "not confirmed", f.first_seen_t_s, f.uav,
                  f.lon_deg, f.lat_deg);
    body += one;
  }
  core::write_file_atomic(dir / "saliency.kml", kml_document("saliency map: " + c.scene.source, body));
}

void write_path_files(const SarResult& r, const SarConfig& c, const std::filesystem::path& dir) {
  ojson fc;
  fc["type"] = "FeatureCollection";
  fc["features"] = ojson::array();
  auto feature = [&](const char* type, ojson coordinates, ojson props) {
    fc["features"].push_back({{"type", "Feature"}, {"geometry", {{"type", type}, {"coordinates", coordinates}}},
                              {"properties", props}});
  };
  feature("Polygon", ojson::array({coords(to_geo(c, r.area_en), true, false)}), {{"name", "area"}});
  std::string kml = "<Placemark><name>area</name><Polygon><outerBoundaryIs><LinearRing><coordinates>" +
                    kml_coords(to_geo(c, r.area_en), true) + "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>\n";
  for (const auto& u : r.uavs) {
    const std::string id = std::to_string(u.id);
    if (u.part_en.size() >= 3)
      feature("Polygon", ojson::array({coords(to_geo(c, u.part_en), true, false)}), {{"name", "part"}, {"uav", u.id}});
    feature("LineString", coords(track(u), false, true), {{"name", "flown"}, {"uav", u.id}});
    kml += "<Placemark><name>UAV " + id + " flown</name><LineString><altitudeMode>relativeToGround</altitudeMode><coordinates>" +
           kml_coords(track(u), false) + "</coordinates></LineString></Placemark>\n";
  }
  core::write_file_atomic(dir / "paths.geojson", fc.dump(1) + "\n");
  core::write_file_atomic(dir / "paths.kml", kml_document("flown paths: " + c.scene.source, kml));
}

void render_sar_report_png(const SarResult& r, const SarConfig& c, const std::filesystem::path& file) {
  const gis::LocalFrame scene(c.scene.origin);
  auto en_of = [&](double lat, double lon) {
    const auto e = scene.to_enu(gis::LatLonAlt{lat, lon, c.scene.origin.alt_m});
    return Eigen::Vector2d(e.e_m, e.n_m);
  };
  std::vector<std::vector<Eigen::Vector2d>> tracks;
  Eigen::Vector2d lo = r.area_en.front(), hi = r.area_en.front();
  auto grow = [&](const Eigen::Vector2d& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  for (const auto& p : r.area_en) grow(p);
  for (const auto& u : r.uavs) {
    tracks.emplace_back();
    for (const auto& s : u.flight.telemetry) tracks.back().push_back(en_of(s.position.lat_deg, s.position.lon_deg));
    for (const auto& p : tracks.back()) grow(p);
  }
  Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d(10, 10));
  lo -= span * 0.06, hi += span * 0.06, span = hi - lo;
  const double scale = 1100 / std::max(span.x(), span.y());
  const int w = static_cast<int>(std::ceil(span.x() * scale)), h = static_cast<int>(std::ceil(span.y() * scale));
  const int legend_h = 90;
  cv::Mat img(h + legend_h, std::max(w, 900), CV_8UC3, cv::Scalar(245, 245, 240));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * scale)),
                     static_cast<int>(std::lround((hi.y() - p.y()) * scale)));
  };
  auto poly_of = [&](const std::vector<Eigen::Vector2d>& en) {
    std::vector<cv::Point> p;
    for (const auto& q : en) p.push_back(px(q));
    return p;
  };
  const cv::Scalar uav_colour[] = {{30, 30, 220}, {200, 110, 0}, {0, 150, 60}, {160, 40, 160}};
  cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly_of(r.area_en)}, cv::Scalar(205, 235, 205), cv::LINE_AA);
  for (const auto& u : r.uavs)
    if (u.part_en.size() >= 3)
      cv::polylines(img, std::vector<std::vector<cv::Point>>{poly_of(u.part_en)}, true, uav_colour[u.id % 4] * 0.5 + cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
  cv::polylines(img, std::vector<std::vector<cv::Point>>{poly_of(r.area_en)}, true, cv::Scalar(40, 120, 40), 2, cv::LINE_AA);
  for (size_t i = 0; i < tracks.size(); ++i)
    for (size_t k = 1; k < tracks[i].size(); ++k)
      cv::line(img, px(tracks[i][k - 1]), px(tracks[i][k]), uav_colour[i % 4], 1, cv::LINE_AA);
  for (const auto& p : c.scene.pads) {
    const auto q = px(en_of(p.lat_deg, p.lon_deg));
    cv::drawMarker(img, q, cv::Scalar(0, 0, 0), cv::MARKER_TRIANGLE_UP, 16, 2, cv::LINE_AA);
    cv::putText(img, "pad " + std::to_string(p.uav), q + cv::Point(10, 16), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (const auto& d : c.scene.distractors) {  // distractors: cars blue squares, warm patches orange diamonds
    const auto q = px(en_of(d.lat_deg, d.lon_deg));
    cv::drawMarker(img, q, d.car ? cv::Scalar(160, 60, 0) : cv::Scalar(0, 140, 255), d.car ? cv::MARKER_SQUARE : cv::MARKER_DIAMOND, 12, 2, cv::LINE_AA);
  }
  std::vector<bool> found(c.scene.bodies.size(), false);
  for (const auto& f : r.findings)
    if (f.truth >= 0) found[f.truth] = true;
  for (size_t b = 0; b < c.scene.bodies.size(); ++b) {  // the truth: found ringed green, missed a red cross
    const auto q = px(en_of(c.scene.bodies[b].lat_deg, c.scene.bodies[b].lon_deg));
    if (found[b]) cv::circle(img, q, 9, cv::Scalar(0, 150, 0), 2, cv::LINE_AA);
    else cv::drawMarker(img, q, cv::Scalar(0, 0, 230), cv::MARKER_TILTED_CROSS, 18, 3, cv::LINE_AA);
  }
  for (const auto& f : r.findings) {  // the map: confirmed filled (certainty written), others hollow
    const auto q = px(Eigen::Vector2d(f.e_m, f.n_m));
    if (f.is_body) {
      cv::circle(img, q, 4, f.truth >= 0 ? cv::Scalar(0, 0, 0) : cv::Scalar(0, 0, 230), cv::FILLED, cv::LINE_AA);
      char cert[16];
      std::snprintf(cert, sizeof cert, "%.2f", f.certainty);
      cv::putText(img, cert, q + cv::Point(8, -6), cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    } else {
      cv::circle(img, q, 4, cv::Scalar(120, 120, 120), 1, cv::LINE_AA);
    }
  }
  const double bar_m = span.x() > 600 ? 200 : (span.x() > 250 ? 100 : 50);
  cv::line(img, {15, h - 15}, {15 + static_cast<int>(bar_m * scale), h - 15}, cv::Scalar(0, 0, 0), 3);
  cv::putText(img, std::to_string(static_cast<int>(bar_m)) + " m", {15, h - 23}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(img, {0, h}, {img.cols, h + legend_h}, cv::Scalar(255, 255, 255), cv::FILLED);
  int x = 10;
  for (const auto& u : r.uavs) {
    char label[64];
    std::snprintf(label, sizeof label, "UAV %d (%.0f m)", u.id, u.scan_alt_m);
    cv::line(img, {x, h + 18}, {x + 25, h + 18}, uav_colour[u.id % 4], 3, cv::LINE_AA);
    cv::putText(img, label, {x + 30, h + 23}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    x += 150;
  }
  cv::putText(img, "o found   x missed   * body (certainty)   [] car   <> warm patch", {x, h + 23},
              cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  char stats[256];
  std::snprintf(stats, sizeof stats, "bodies %d/%zu   false positives %d   mean error %.2f m   coverage %.1f%%   min separation %.1f m",
                r.bodies_found, c.scene.bodies.size(), r.false_positives, r.mean_error_m, 100 * r.coverage,
                std::isfinite(r.min_separation_m) ? r.min_separation_m : 0.0);
  cv::putText(img, stats, {10, h + 55}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(file.string() + ": cannot encode the PNG");
  core::write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace kestrel::tasks
