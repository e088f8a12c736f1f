// The traffic-watch mission (traffic_mission.hpp): placement, the frame loop (render -> track ->
// match -> reason -> chart), the PTU's follow mode.
#include "kestrel/tasks/traffic_mission.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <nlohmann/json.hpp>

#include "kestrel/gis/road_network.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/traffic/event_json.hpp"
#include "kestrel/traffic/event_place.hpp"
#include "kestrel/traffic/gis_feed.hpp"
#include "kestrel/vision/traffic_scene.hpp"
#include "traffic_mission_internal.hpp"

namespace kestrel::tasks {
namespace {

constexpr double kDeg = std::numbers::pi / 180;

gis::LatLonAlt area_centre(const Area& a) {
  double lat = 0, lon = 0;
  for (const auto& v : a.vertices) lat += v.lat_deg, lon += v.lon_deg;
  const double n = static_cast<double>(std::max<std::size_t>(1, a.vertices.size()));
  return {lat / n, lon / n, 0};
}

// The newest time among the events an event was recognised from (its "because" tree), else its own.
double newest_time(const nlohmann::json& j) {
  double t = -std::numeric_limits<double>::infinity();
  if (j.is_object()) {
    for (const char* k : {"t", "t_start", "t_end"})
      if (j.contains(k) && j[k].is_number()) t = std::max(t, j[k].get<double>());
    if (j.contains("because")) {
      double inner = -std::numeric_limits<double>::infinity();
      for (const auto& c : j["because"]) inner = std::max(inner, newest_time(c));
      if (std::isfinite(inner)) return inner;
    }
  }
  return t;
}

// The track ids of the event's cars, in parameter order: {"car", [tracks]} objects.
std::vector<std::pair<std::string, std::string>> car_tracks(const nlohmann::json& j) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [k, v] : j.items())
    if (v.is_object() && v.contains("tracks") && v["tracks"].is_array() && !v["tracks"].empty())
      out.emplace_back(k, v["tracks"].back().get<std::string>());
  return out;
}

}  // namespace

std::vector<TrafficUav> place_traffic_uavs(const TrafficMissionConfig& c) {
  validate_area(c.area, 5000);
  const gis::LatLonAlt centre = area_centre(c.area);
  const gis::LocalFrame frame(centre);
  double e0 = 1e300, e1 = -1e300, n0 = 1e300, n1 = -1e300;
  for (const auto& v : c.area.vertices) {
    const gis::Enu p = frame.to_enu(v);
    e0 = std::min(e0, p.e_m), e1 = std::max(e1, p.e_m), n0 = std::min(n0, p.n_m), n1 = std::max(n1, p.n_m);
  }
  const double w = 2 * c.alt_m * std::tan(0.5 * c.hfov_deg * kDeg);
  const double h = w * c.image_height_px / c.image_width_px;
  const int cols = std::max(1, static_cast<int>(std::ceil((e1 - e0) / (w * (1 - c.overlap)) - 1e-9)));
  const int rows = std::max(1, static_cast<int>(std::ceil((n1 - n0) / (h * (1 - c.overlap)) - 1e-9)));
  const int needed = cols * rows + (c.follower ? 1 : 0);
  if (needed > c.max_uavs)
    throw AreaError(c.area.source + ": covering the area at " + std::to_string(c.alt_m) + " m takes " + std::to_string(needed) +
                    " UAVs" + (c.follower ? " (with the follower)" : "") + ", more than " + std::to_string(c.max_uavs));
  std::vector<TrafficUav> out;
  for (int r = 0; r < rows; ++r)
    for (int k = 0; k < cols; ++k) {
      TrafficUav u;
      u.id = static_cast<int>(out.size());
      u.centre_e_m = e0 + (e1 - e0) * (k + 0.5) / cols;
      u.centre_n_m = n1 - (n1 - n0) * (r + 0.5) / rows;
      u.footprint_w_m = w, u.footprint_h_m = h;
      u.position = frame.to_geodetic(gis::Enu{u.centre_e_m, u.centre_n_m, c.ground_alt_m + c.alt_m});
      u.position.alt_m = c.ground_alt_m + c.alt_m;
      out.push_back(u);
    }
  if (c.follower) {
    TrafficUav u;
    u.id = static_cast<int>(out.size());
    u.footprint_w_m = w, u.footprint_h_m = h;
    u.position = frame.to_geodetic(gis::Enu{0, 0, c.ground_alt_m + c.alt_m});
    u.position.alt_m = c.ground_alt_m + c.alt_m;
    u.follower = true;
    out.push_back(u);
  }
  return out;
}

TrafficMissionResult run_traffic_mission(const TrafficMissionConfig& c, const gis::RoadNetwork& roads,
                                         const vision::FcdScene& fcd, const TrafficMissionSinks& sinks) {
  TrafficMissionResult res;
  res.uavs = place_traffic_uavs(c);
  gis::LatLonAlt centre = area_centre(c.area);
  centre.alt_m = c.ground_alt_m;
  const gis::LocalFrame frame(centre);

  // The chart first: a chart that does not load is bad input, before anything runs.
  auto chart = hcsm::load_chart(c.chart);
  hcsm::InterpreterOptions io;
  io.trace = sinks.trace;
  hcsm::Interpreter chart_run(chart, io);

  // The scene and the cameras (a thermal and a colour camera per UAV, nadir at rest).
  double half = 0;
  for (const auto& u : res.uavs)
    half = std::max({half, std::abs(u.centre_e_m) + u.footprint_w_m, std::abs(u.centre_n_m) + u.footprint_w_m});
  half += 20;
  vision::Renderer renderer(vision::traffic_scene(roads, centre, half, c.seed, std::max(0.1, 2 * half / 7000)));
  const vision::CameraModel thermal = vision::CameraModel::from_fov("thermal", {c.image_width_px, c.image_height_px}, c.hfov_deg);
  const vision::CameraModel colour = vision::CameraModel::from_fov("colour", {c.image_width_px, c.image_height_px}, c.hfov_deg);
  struct Uav {
    int th = 0, co = 0;
    vision::VehiclePose pose;
    vision::PtuAngles ptu;
    double bias_n = 0, bias_e = 0, bias_roll = 0, bias_pitch = 0, bias_yaw = 0;
  };
  std::vector<Uav> uavs;
  std::mt19937_64 rng(c.seed * 6364136223846793005ULL + 1442695040888963407ULL);
  std::normal_distribution<double> unit(0.0, 1.0);
  for (const auto& u : res.uavs) {
    Uav x;
    x.th = renderer.add_camera(thermal, vision::Band::Thermal);
    x.co = renderer.add_camera(colour, vision::Band::Colour);
    x.pose.position = u.position;
    x.bias_n = c.position_bias_m * unit(rng), x.bias_e = c.position_bias_m * unit(rng);
    x.bias_roll = c.attitude_bias_deg * unit(rng), x.bias_pitch = c.attitude_bias_deg * unit(rng);
    x.bias_yaw = c.yaw_bias_deg * unit(rng);
    uavs.push_back(x);
  }

  vision::TrackerConfig tc = c.tracker;
  tc.ground_alt_m = c.ground_alt_m;
  if (tc.sigmas.north_m == 0 && tc.sigmas.roll_deg == 0) {
    tc.sigmas.north_m = tc.sigmas.east_m = c.position_bias_m;
    tc.sigmas.down_m = c.position_bias_m;
    tc.sigmas.roll_deg = tc.sigmas.pitch_deg = std::hypot(c.attitude_bias_deg, c.attitude_noise_deg);
    tc.sigmas.yaw_deg = std::hypot(c.yaw_bias_deg, c.attitude_noise_deg);
    tc.sigmas.pixel_px = 1;
  }
  vision::VehicleTracker tracker(&roads, centre, tc);

  // The reasoning online.
  traffic::SymbolTable sym;
  const traffic::RoadContext ctx = traffic::make_road_context(roads, sym);
  traffic::ChronicleSet set;
  const traffic::Vocabulary vocab = traffic::traffic_vocabulary();
  reasoning::parse_chronicles(traffic::standard_traffic_chronicles(), "traffic.chron (built in)", vocab, sym, set);
  reasoning::finalize_chronicles(set, vocab);
  // Online: the matcher decides after matcher_lag_s (and at least matcher_lag_fixes fixes), each fix its
  // own column; the pipeline's reorder bound covers only the disorder between tracks that leaves.
  gis::MatcherConfig mc;
  mc.lag_s = c.matcher_lag_s;
  mc.lag = c.matcher_lag_fixes;
  mc.aggregate_s = 0;
  traffic::TrafficConfig tcfg = c.traffic;
  tcfg.reorder.max_delay_s = c.reorder_s;
  traffic::TrafficPipeline pipe(ctx, sym, set, tcfg);
  traffic::GisMatchFeed feed(roads, sym, mc);
  traffic::EventWriter writer(set, sym, [&](traffic::Symbol car) -> const std::vector<traffic::Symbol>& { return pipe.tracks_of(car); });
  writer.set_where(traffic::event_place(roads, sym, pipe));  // lat/lon in events.jsonl, as `kestrel traffic`

  detail::TruthScorer truth(frame, c.area, c.truth_gate_m);
  std::vector<traffic::Event> events;
  std::vector<traffic::RoadPosition> positions;
  double now = 0, newest_pushed = -1e300;
  auto drain = [&] {
    for (const auto& e : events) {
      if (!writer.reportable(e)) continue;
      TrafficEventRecord r;
      r.json = writer.to_json(e, false);
      r.name = sym.text(e.name);
      r.emitted_s = now;
      const auto explained = nlohmann::json::parse(writer.to_json(e, true));
      r.after_event_s = now - newest_time(explained);
      r.latency_s = now - (newest_pushed - tcfg.reorder.max_delay_s);
      r.lat_deg = r.lon_deg = std::numeric_limits<double>::quiet_NaN();
      const auto cars = car_tracks(explained);
      hcsm::ValueMap data;
      for (const auto& [param, track] : cars) data.emplace_back(param, hcsm::Value(track));
      if (!cars.empty()) {
        data.emplace_back("car", hcsm::Value(cars.front().second));
        const auto id = static_cast<std::uint32_t>(std::strtoul(cars.front().second.c_str(), nullptr, 10));
        if (const auto p = tracker.position_of(id)) r.lat_deg = p->lat_deg, r.lon_deg = p->lon_deg;
      }
      if (explained.contains("lat") && explained.contains("lon") && explained["lat"].is_number())
        r.lat_deg = explained["lat"].get<double>(), r.lon_deg = explained["lon"].get<double>();
      chart_run.enqueue({"traffic." + r.name, hcsm::Value(std::move(data))});
      if (sinks.event) sinks.event(r);
      res.events.push_back(std::move(r));
    }
    events.clear();
  };
  auto push = [&] {
    for (const auto& p : positions) {
      newest_pushed = std::max(newest_pushed, p.t_s);
      pipe.push(p, events);
    }
    positions.clear();
    drain();
  };

  const double t0 = c.start_s >= 0 ? c.start_s : fcd.begin_s();
  const double t1 = c.end_s >= 0 ? c.end_s : fcd.end_s();
  const double dt = 1.0 / c.rate_hz;
  chart_run.start(hcsm::Time(static_cast<std::int64_t>(std::llround(t0 * 1e6))));
  std::vector<vision::TrackerView> views(uavs.size());
  double follow_since = -1, next_telemetry = t0;
  for (std::int64_t k = 0;; ++k) {
    now = t0 + static_cast<double>(k) * dt;
    if (now > t1 + 1e-9) break;
    chart_run.step(hcsm::Time(static_cast<std::int64_t>(std::llround(now * 1e6))));
    // The PTU: nadir, or (chart state `follow`) the follower's (else the UAV nearest the target) onto the
    // target. The follower's cameras are rendered and tracked only while it follows.
    const bool follow = chart_run.is_active("follow");
    std::optional<gis::LatLonAlt> target;
    if (follow) {
      if (follow_since < 0) follow_since = now;
      if (auto v = chart_run.variable("target"); v && v->is_string())
        target = tracker.position_of(static_cast<std::uint32_t>(std::strtoul(v->as_string().c_str(), nullptr, 10)));
      if (!target) chart_run.enqueue({"target.lost", hcsm::Value()});
    } else if (follow_since >= 0) {
      res.follows.emplace_back(follow_since, now);
      follow_since = -1;
    }
    int nearest = -1;
    double nearest_m = 1e300;
    if (target && c.follower) nearest = static_cast<int>(uavs.size()) - 1;
    else if (target)
      for (size_t i = 0; i < uavs.size(); ++i) {
        const gis::Enu d = gis::LocalFrame(uavs[i].pose.position).to_enu(*target);
        if (std::hypot(d.e_m, d.n_m) < nearest_m) nearest_m = std::hypot(d.e_m, d.n_m), nearest = static_cast<int>(i);
      }
    renderer.set_objects(vision::vehicle_objects(fcd.at(now), renderer.scene(), c.engine_c));
    views.resize(uavs.size() - (c.follower && nearest < 0 ? 1 : 0));
    for (auto& u : uavs) u.ptu = {0, 90};
    for (size_t i = 0; i < views.size(); ++i) {
      Uav& u = uavs[i];
      if (static_cast<int>(i) == nearest) {
        const gis::Enu d = gis::LocalFrame(u.pose.position).to_enu(*target);
        u.ptu.pan_deg = std::atan2(d.e_m, d.n_m) / kDeg;
        u.ptu.tilt_deg = std::atan2(-d.u_m, std::hypot(d.e_m, d.n_m)) / kDeg;
      }
      vision::TrackerView& v = views[i];
      v.thermal_camera = &renderer.camera(u.th);
      v.colour_camera = &renderer.camera(u.co);
      renderer.render(u.th, u.pose, u.ptu, now, v.thermal);
      renderer.render(u.co, u.pose, u.ptu, now, v.colour);
      // What the UAV believes: bias plus white noise.
      const gis::LocalFrame here(u.pose.position);
      v.vehicle = u.pose;
      v.vehicle.position = here.to_geodetic(gis::Enu{u.bias_e, u.bias_n, 0});
      v.vehicle.roll_deg = u.bias_roll + c.attitude_noise_deg * unit(rng);
      v.vehicle.pitch_deg = u.bias_pitch + c.attitude_noise_deg * unit(rng);
      v.vehicle.yaw_deg = u.bias_yaw + c.attitude_noise_deg * unit(rng);
      v.ptu = u.ptu;
      // The follower measures the tracks it sees (the target beyond the grid); new cars are the grid's
      // (its oblique view of distant cars would start tracks off the area).
      v.start_tracks = !(c.follower && i + 1 == uavs.size());
    }
    const auto points = tracker.step(now, views);
    truth.frame(now, fcd.at(now), points, dt);
    for (const auto& p : points) {
      if (sinks.position) sinks.position(p);
      res.tracks[p.track_id].push_back(p.position);
      feed.push(p.t_s, sym.intern(std::to_string(p.track_id)), p.position.lat_deg, p.position.lon_deg, positions);
    }
    push();
    if (now >= next_telemetry - 1e-9 && sinks.telemetry) {
      nlohmann::ordered_json j;
      j["t"] = std::round(now * 1000) / 1000;
      for (size_t i = 0; i < uavs.size(); ++i)
        j["uavs"].push_back({{"id", i}, {"lat", uavs[i].pose.position.lat_deg}, {"lon", uavs[i].pose.position.lon_deg},
                             {"alt", uavs[i].pose.position.alt_m}, {"pan_deg", uavs[i].ptu.pan_deg}, {"tilt_deg", uavs[i].ptu.tilt_deg}});
      j["live_tracks"] = tracker.live().size();
      j["chart"] = chart_run.configuration();
      sinks.telemetry(j.dump());
      next_telemetry += 1.0;
    }
    if (sinks.uav_frame)
      for (size_t i = 0; i < uavs.size(); ++i) sinks.uav_frame(now, static_cast<int>(i), uavs[i].pose, uavs[i].ptu);
    ++res.frames;
  }
  now = std::min(now, t1);
  feed.flush(positions);
  push();
  pipe.finish(events);
  drain();
  if (follow_since >= 0) res.follows.emplace_back(follow_since, now);
  res.tracker = tracker.stats();
  res.traffic = pipe.stats();
  res.truth = truth.result();
  res.mission_s = t1 - t0;
  return res;
}

}  // namespace kestrel::tasks
