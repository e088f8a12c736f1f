// Mission output files: telemetry CSV, summary JSON, and a PNG map of the flight (OpenCV drawing),
// each written whole to a temporary file and renamed into place (core::AtomicFile).
#include "kestrel/tasks/mission_report.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/kernel/home_frame.hpp"

namespace kestrel::tasks {

namespace {

Eigen::Vector2d en(const TelemetrySample& s) { return kernel::HomeFrame::en_of_ned(s.pos_ned_m); }

double round_to(double v, double unit) { return std::round(v / unit) * unit; }

}  // namespace

void write_telemetry_csv(const MissionResult& r, const std::filesystem::path& file) {
  std::string out = "t,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground\n";
  char line[256];
  for (const auto& s : r.telemetry) {
    std::snprintf(line, sizeof line, "%.2f,%.8f,%.8f,%.3f,%.3f,%.3f,%.3f,%.2f,", s.t_s, s.position.lat_deg,
                  s.position.lon_deg, s.position.alt_m + 0.0, s.vel_ned_mps.x() + 0.0, s.vel_ned_mps.y() + 0.0,
                  s.vel_ned_mps.z() + 0.0, s.yaw_deg + 0.0);
    out += line;
    out += s.mode;
    out += s.on_ground ? ",1\n" : ",0\n";
  }
  core::write_file_atomic(file, out);
}

void write_summary_json(const MissionResult& r, const MissionConfig& c, const std::filesystem::path& file) {
  nlohmann::ordered_json j;
  j["complete"] = true;  // written last, only by a run that finished (kestrel mission run)
  j["path_kind"] = c.path_kind;  // before `area`: a new key in j would move the object `area` refers to
  auto& area = j["area"];
  area["source"] = c.area.source;
  for (const auto& v : c.area.vertices) area["polygon"].push_back({v.lat_deg, v.lon_deg});
  area["area_m2"] = round_to(polygon_area_m2(r.area_en), 0.1);
  j["home"] = {r.home.lat_deg, r.home.lon_deg};
  j["alt_m"] = c.alt_m;
  j["chart"] = c.chart.string();
  j["plan"] = {{"line_spacing_m", round_to(r.line_spacing_m, 0.01)},
               {"swath_width_m", round_to(r.swath_width_m, 0.01)},
               {"scan_waypoints", r.scan_path_en.size()},
               {"scan_path_length_m", round_to(r.planned_scan_length_m, 0.1)}};
  j["path_length_m"] = round_to(r.flown_length_m, 0.1);
  j["flight_time_s"] = round_to(r.flight_time_s, 0.01);
  j["sim_time_s"] = round_to(r.sim_time_s, 0.01);
  j["modes_visited"] = r.modes_visited;
  j["finished"] = r.finished;
  j["landed"] = r.landed;
  j["landing_error_m"] = round_to(r.landing_error_m, 0.001);
  j["coverage"] = round_to(r.coverage, 0.0001);
  if (!c.earlier_scans_en.empty()) j["coverage_all_runs"] = round_to(r.coverage_all_runs, 0.0001);
  if (r.facade) {
    auto& f = j["facade_coverage"];
    f["fraction"] = round_to(r.facade->fraction, 0.0001);
    f["per_facade"] = nlohmann::ordered_json::array();
    for (double v : r.facade->per_facade) f["per_facade"].push_back(round_to(v, 0.0001));
    f["cells"] = r.facade->cells;
  }
  // Why the mission ended: "completed" (flown as planned, landed), or the chart's failsafe outcome.
  j["ended"] = r.outcome.empty() ? (r.finished && r.landed ? "completed" : "not finished") : "failsafe";
  j["end_reason"] = r.outcome.empty() ? (r.finished && r.landed ? "mission complete" : "the chart did not finish")
                                      : r.outcome;
  j["failsafe_events"] = nlohmann::ordered_json::array();
  for (const auto& [t, e] : r.failsafe_events) j["failsafe_events"].push_back({{"event", e}, {"t_s", round_to(t, 0.01)}});
  j["monitors"] = nlohmann::ordered_json::array();
  for (const auto& m : r.monitored) j["monitors"].push_back({{"rule", m.name}, {"formula", m.formula}});
  j["monitor_violation_count"] = r.violation_count;
  j["monitor_violations"] = nlohmann::ordered_json::array();
  for (const auto& v : r.violations) j["monitor_violations"].push_back({{"rule", v.rule}, {"t_s", round_to(v.t_s, 0.001)}});
  core::write_file_atomic(file, j.dump(2) + "\n");
}

void render_flight_png(const MissionResult& r, const std::filesystem::path& file) {
  // World bounds (east/north metres) over area, plan, flight and home, with a margin.
  Eigen::Vector2d lo(0, 0), hi(0, 0);
  auto grow = [&](const Eigen::Vector2d& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  for (const auto& p : r.area_en) grow(p);
  for (const auto& s : r.telemetry) grow(en(s));
  Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d(10, 10));
  lo -= span * 0.08;
  hi += span * 0.08;
  span = hi - lo;
  const int kMaxSide = 1200;
  double scale = kMaxSide / std::max(span.x(), span.y());  // pixels per metre
  const int legend_h = 70;
  int w = static_cast<int>(std::ceil(span.x() * scale)), h = static_cast<int>(std::ceil(span.y() * scale));
  cv::Mat img(h + legend_h, w, CV_8UC3, cv::Scalar(245, 245, 240));
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) * scale)),
                     static_cast<int>(std::lround((hi.y() - p.y()) * scale)));
  };

  // 50 m grid.
  for (double e = std::ceil(lo.x() / 50) * 50; e < hi.x(); e += 50)
    cv::line(img, px({e, lo.y()}), px({e, hi.y()}), cv::Scalar(225, 225, 220), 1);
  for (double n = std::ceil(lo.y() / 50) * 50; n < hi.y(); n += 50)
    cv::line(img, px({lo.x(), n}), px({hi.x(), n}), cv::Scalar(225, 225, 220), 1);

  // Area.
  std::vector<cv::Point> poly;
  for (const auto& p : r.area_en) poly.push_back(px(p));
  if (!poly.empty()) cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(200, 235, 200), cv::LINE_AA);

  // Camera swath actually seen while scanning (translucent).
  cv::Mat swath = img.clone();
  int swath_px = std::max(1, static_cast<int>(r.swath_width_m * scale));
  for (size_t i = 1; i < r.telemetry.size(); ++i) {
    const auto &a = r.telemetry[i - 1], &b = r.telemetry[i];
    if (a.mode == "scan" && b.mode == "scan")
      cv::line(swath, px(en(a)), px(en(b)),
               cv::Scalar(150, 205, 150), swath_px, cv::LINE_AA);
  }
  cv::addWeighted(swath, 0.6, img, 0.4, 0, img);
  cv::polylines(img, std::vector<std::vector<cv::Point>>{poly}, true, cv::Scalar(40, 120, 40), 2, cv::LINE_AA);

  // Planned lawnmower path (thin grey).
  for (size_t i = 1; i < r.scan_path_en.size(); ++i)
    cv::line(img, px(r.scan_path_en[i - 1]), px(r.scan_path_en[i]), cv::Scalar(150, 150, 150), 1, cv::LINE_AA);

  // Flown path, coloured by mode (BGR).
  const std::map<std::string, cv::Scalar> colours = {
      {"takeoff", {0, 140, 255}}, {"transit", {200, 120, 0}}, {"scan", {30, 30, 220}},
      {"return", {160, 40, 160}}, {"land", {0, 90, 200}}};
  auto colour_of = [&](const std::string& m) {
    auto it = colours.find(m);
    return it == colours.end() ? cv::Scalar(60, 60, 60) : it->second;
  };
  for (size_t i = 1; i < r.telemetry.size(); ++i) {
    const auto &a = r.telemetry[i - 1], &b = r.telemetry[i];
    cv::line(img, px(en(a)), px(en(b)),
             colour_of(b.mode), 2, cv::LINE_AA);
  }

  // Home and landing point.
  cv::Point home = px({0, 0});
  cv::drawMarker(img, home, cv::Scalar(0, 0, 0), cv::MARKER_TRIANGLE_UP, 18, 2, cv::LINE_AA);
  cv::putText(img, "home", home + cv::Point(12, 5), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  if (!r.telemetry.empty()) {
    const auto& last = r.telemetry.back();
    cv::drawMarker(img, px(en(last)), cv::Scalar(0, 0, 200), cv::MARKER_TILTED_CROSS,
                   12, 2, cv::LINE_AA);
  }

  // North arrow and scale bar.
  cv::arrowedLine(img, {w - 30, 60}, {w - 30, 20}, cv::Scalar(0, 0, 0), 2, cv::LINE_AA, 0, 0.3);
  cv::putText(img, "N", {w - 36, 78}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  double bar_m = span.x() > 600 ? 200 : (span.x() > 250 ? 100 : 50);
  cv::Point b0(15, h - 15), b1(15 + static_cast<int>(bar_m * scale), h - 15);
  cv::line(img, b0, b1, cv::Scalar(0, 0, 0), 3);
  cv::putText(img, std::to_string(static_cast<int>(bar_m)) + " m", b0 + cv::Point(0, -8), cv::FONT_HERSHEY_SIMPLEX,
              0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);

  // Legend and figures.
  cv::rectangle(img, {0, h}, {w, h + legend_h}, cv::Scalar(255, 255, 255), cv::FILLED);
  int x = 10;
  for (const char* m : {"takeoff", "transit", "scan", "return", "land"}) {
    cv::line(img, {x, h + 20}, {x + 25, h + 20}, colour_of(m), 3, cv::LINE_AA);
    cv::putText(img, m, {x + 30, h + 25}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    x += 120;
  }
  char stats[256];
  std::snprintf(stats, sizeof stats, "flight %.0f s   path %.0f m   spacing %.1f m   coverage %.1f%%   landed %.2f m from home",
                r.flight_time_s, r.flown_length_m, r.line_spacing_m, r.coverage * 100, r.landing_error_m);
  cv::putText(img, stats, {10, h + 55}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);

  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(file.string() + ": cannot encode the PNG");
  core::write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace kestrel::tasks
