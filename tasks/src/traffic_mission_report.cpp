// The traffic-watch mission's picture and summary (traffic_mission.hpp).
#include <cmath>
#include <map>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/tasks/traffic_mission.hpp"
#include "kestrel/vision/traffic_scene.hpp"

namespace kestrel::tasks {

void write_traffic_picture(const std::filesystem::path& file, const gis::RoadNetwork& roads, const TrafficMissionConfig& c,
                           const TrafficMissionResult& r) {
  double lat = 0, lon = 0;
  for (const auto& v : c.area.vertices) lat += v.lat_deg, lon += v.lon_deg;
  const double nv = static_cast<double>(std::max<std::size_t>(1, c.area.vertices.size()));
  const gis::LocalFrame frame(gis::LatLonAlt{lat / nv, lon / nv, 0});
  double half = 10;
  for (const auto& v : c.area.vertices) {
    const gis::Enu e = frame.to_enu(v);
    half = std::max({half, std::abs(e.e_m), std::abs(e.n_m)});
  }
  half *= 1.25;
  const int n = 1000;
  const double k = n / (2 * half);
  auto px = [&](const gis::LatLonAlt& p) {
    const gis::Enu e = frame.to_enu(p);
    return cv::Point(static_cast<int>(std::lround((e.e_m + half) * k)), static_cast<int>(std::lround((half - e.n_m) * k)));
  };
  auto px_en = [&](double e, double nn) {
    return cv::Point(static_cast<int>(std::lround((e + half) * k)), static_cast<int>(std::lround((half - nn) * k)));
  };
  cv::Mat img(n, n, CV_8UC3, cv::Scalar(225, 238, 228));
  for (const auto& road : roads.roads()) {
    std::vector<cv::Point> pts;
    for (const auto& p : road.geometry_wgs84) pts.push_back(px(p));
    cv::polylines(img, pts, false, cv::Scalar(150, 150, 150), std::max(1, static_cast<int>(road.width_m * k)), cv::LINE_AA);
  }
  std::vector<cv::Point> ring;
  for (const auto& v : c.area.vertices) ring.push_back(px(v));
  cv::polylines(img, ring, true, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
  for (const auto& u : r.uavs) {
    if (!u.follower)  // the follower's footprint moves with its PTU
      cv::rectangle(img, px_en(u.centre_e_m - u.footprint_w_m / 2, u.centre_n_m + u.footprint_h_m / 2),
                    px_en(u.centre_e_m + u.footprint_w_m / 2, u.centre_n_m - u.footprint_h_m / 2), cv::Scalar(200, 120, 40), 1);
    cv::drawMarker(img, px_en(u.centre_e_m, u.centre_n_m), cv::Scalar(200, 120, 40), cv::MARKER_TRIANGLE_UP, 14, 2);
  }
  for (const auto& [id, pts] : r.tracks) {
    std::vector<cv::Point> line;
    for (const auto& p : pts) line.push_back(px(p));
    const cv::Vec3b col = vision::vehicle_colour(std::to_string(id * 7919u));
    cv::polylines(img, line, false, cv::Scalar(col[0], col[1], col[2]), 1, cv::LINE_AA);
  }
  std::map<std::string, cv::Scalar> colours{{"overtake", {0, 140, 255}}, {"turn", {160, 0, 160}}, {"reckless_overtake", {0, 0, 230}}};
  for (const auto& e : r.events) {
    if (!std::isfinite(e.lat_deg)) continue;
    auto it = colours.find(e.name);
    const cv::Scalar col = it != colours.end() ? it->second : cv::Scalar(60, 60, 60);
    const cv::Point p = px({e.lat_deg, e.lon_deg, 0});
    cv::circle(img, p, 6, col, 2, cv::LINE_AA);
    if (e.name != "enter_crossing" && e.name != "leave_crossing")
      cv::putText(img, e.name, p + cv::Point(8, -4), cv::FONT_HERSHEY_SIMPLEX, 0.38, col, 1, cv::LINE_AA);
  }
  cv::putText(img, "tracks " + std::to_string(r.tracks.size()) + ", events " + std::to_string(r.events.size()) + ", UAVs " +
                       std::to_string(r.uavs.size()),
              {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(file.string() + ": cannot encode the PNG");
  core::write_file_atomic(file, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

std::string traffic_summary_json(const TrafficMissionConfig& c, const TrafficMissionResult& r) {
  nlohmann::ordered_json j;
  j["uavs"] = nlohmann::ordered_json::array();
  for (const auto& u : r.uavs)
    j["uavs"].push_back({{"id", u.id}, {"lat", u.position.lat_deg}, {"lon", u.position.lon_deg}, {"alt_m", u.position.alt_m},
                         {"footprint_m", {u.footprint_w_m, u.footprint_h_m}}, {"follower", u.follower}});
  j["alt_agl_m"] = c.alt_m;
  j["rate_hz"] = c.rate_hz;
  j["frames"] = r.frames;
  j["mission_s"] = r.mission_s;
  j["tracker"] = {{"started", r.tracker.started}, {"lost", r.tracker.lost}, {"reacquired", r.tracker.reacquired}, {"reidentified", r.tracker.reidentified},
                  {"dropped", r.tracker.dropped}, {"merged", r.tracker.merged}};
  j["pipeline"] = {{"positions", r.traffic.positions}, {"late", r.traffic.late}, {"outliers", r.traffic.outliers},
                   {"off_road", r.traffic.off_road}, {"cars", r.traffic.cars}, {"relinks", r.traffic.relinks}};
  std::map<std::string, int> counts;
  double sum = 0, worst = 0, after_sum = 0;
  std::vector<double> lat;
  for (const auto& e : r.events) {
    ++counts[e.name];
    after_sum += e.after_event_s;
    sum += e.latency_s;
    worst = std::max(worst, e.latency_s);
    lat.push_back(e.latency_s);
  }
  std::sort(lat.begin(), lat.end());
  j["events"] = counts;
  j["latency_s"] = {{"mean", r.events.empty() ? 0 : sum / static_cast<double>(r.events.size())},
                    {"p95", lat.empty() ? 0 : lat[static_cast<size_t>(0.95 * static_cast<double>(lat.size() - 1))]},
                    {"max", worst},
                    {"mean_after_event", r.events.empty() ? 0 : after_sum / static_cast<double>(r.events.size())}};
  j["follows"] = r.follows;
  const auto& t = r.truth;
  j["truth"] = {{"positions", t.positions}, {"matched", t.matched}, {"rms_m", t.rms_m}, {"max_m", t.max_m},
                {"identity_switches", t.identity_switches}, {"vehicle_minutes", t.vehicle_minutes},
                {"switches_per_10_vehicle_minutes", t.vehicle_minutes > 0 ? 10 * t.identity_switches / t.vehicle_minutes : 0},
                {"seen_fraction", t.seen_fraction}};
  return j.dump(1) + "\n";
}

}  // namespace kestrel::tasks
