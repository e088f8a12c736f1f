// Search and rescue, the flight: every UAV's flight node and cameras in one lockstep loop on one
// Executive, the separation monitored each tick, the saliency maps merged and scored at the end.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include <nlohmann/json.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "mission_flight.hpp"
#include "sar_internal.hpp"

namespace kestrel::tasks {

namespace {

constexpr double kMatchRadiusM = 5.0;  // a confirmed body within this of a scene body found it
constexpr double kDeg = 180.0 / std::numbers::pi;

/// One UAV's mission settings: its pad as home, its layer, its planned path (ENU of the pad).
MissionConfig uav_mission(const SarConfig& c, const SarUav& u, std::uint64_t seed) {
  MissionConfig m = c.mission;
  const SarPad& pad = pad_of(c.scene, u.id);
  m.home = gis::LatLonAlt{pad.lat_deg, pad.lon_deg, 0};
  m.alt_m = u.scan_alt_m;
  m.swath_m = u.swath_m;
  m.path_kind = "survey";
  const gis::LocalFrame scene(c.scene.origin), home(*m.home);
  m.area = Area{};
  m.area.source = c.mission.area.source;
  for (const auto& p : u.part_en) m.area.vertices.push_back(scene.to_geodetic(gis::Enu{p.x(), p.y(), 0}));
  m.path_enu_m.clear();
  for (const auto& p : u.flight.scan_path_en) {
    const auto g = scene.to_geodetic(gis::Enu{p.x(), p.y(), 0});
    const auto e = home.to_enu(gis::LatLonAlt{g.lat_deg, g.lon_deg, 0});
    m.path_enu_m.emplace_back(e.e_m, e.n_m, u.scan_alt_m);
  }
  // The flight node's fence: the plan's one inclusion zone, moved into the pad's frame.
  int inclusions = 0;
  for (const auto& z : c.fence) inclusions += z.inclusion;
  if (inclusions == 1 && c.fence.size() == 1) {
    std::vector<Eigen::Vector2d> ne;
    for (const auto& p : zone_polygon_en(c.fence[0], *m.home)) ne.emplace_back(p.y(), p.x());
    m.geofence = kernel::Geofence(ne, 1e9);
  }
  m.vehicle.seed = seed;
  const double w = c.scene.wind_speed_mps, from = c.scene.wind_dir_deg / kDeg;
  m.vehicle.wind.mean_ned_mps = Eigen::Vector3d(-w * std::cos(from), -w * std::sin(from), 0);
  return m;
}

/// Where the UAV is (truth) or believes it is (estimate + thesis-like attitude noise).
vision::VehiclePose pose_of(const kernel::VehicleState& s, const kernel::HomeFrame& f, double ground_alt) {
  vision::VehiclePose p;
  p.position = f.to_geodetic(s.pos_ned_m);
  p.position.alt_m = ground_alt + s.alt_m();
  p.roll_deg = s.roll_rad * kDeg, p.pitch_deg = s.pitch_rad * kDeg, p.yaw_deg = s.yaw_rad * kDeg;
  return p;
}

}  // namespace

SarResult run_sar_mission(const SarConfig& c, kernel::VirtualClock& clock, const SarObserver& obs) {
  validate_sar(c);
  SarResult res;
  res.uavs = plan_sar(c);
  const gis::LocalFrame scene_frame(c.scene.origin);
  for (const auto& v : c.mission.area.vertices) {
    const auto e = scene_frame.to_enu(v);
    res.area_en.emplace_back(e.e_m, e.n_m);
  }
  const int n = c.uavs;
  std::vector<MissionConfig> missions;
  for (auto& u : res.uavs) {
    if (u.flight.scan_path_en.empty())
      throw core::InputError(c.mission.area.source, "area: UAV " + std::to_string(u.id) +
                                                        "'s part is too small for a scan line (expected a larger area)");
    missions.push_back(uav_mission(c, u, c.scene.ground_seed * 16 + 1 + u.id));  // gusts and sensor noise differ by scene
  }
  std::vector<std::unique_ptr<detail::VehicleFlight>> flights;
  std::vector<Eigen::Vector2d> pad_en;
  for (int i = 0; i < n; ++i) {
    flights.push_back(std::make_unique<detail::VehicleFlight>(missions[i], obs.trace ? obs.trace(i) : nullptr,
                                                              "uav" + std::to_string(i)));
    if (obs.telemetry) flights.back()->on_sample = [&obs, i](const TelemetrySample& s) { obs.telemetry(i, s); };
    const auto e = scene_frame.to_enu(*missions[i].home);
    pad_en.emplace_back(e.e_m, e.n_m);
    res.uavs[i].flight.scan_path_en.clear();
  }

  // The cameras: the ground baked to cover the area and the pads.
  double extent = 60;
  for (const auto& p : res.area_en) extent = std::max(extent, p.cwiseAbs().maxCoeff() + 40);
  for (const auto& p : pad_en) extent = std::max(extent, p.cwiseAbs().maxCoeff() + 40);
  SarEyes eyes(c, extent);
  vision::SaliencyConfig sc;
  sc.origin = c.scene.origin;
  std::vector<std::unique_ptr<vision::SaliencyMap>> maps;
  std::mt19937_64 noise(c.scene.ground_seed * 7919 + 11);
  std::normal_distribution<double> gauss(0, 1);
  for (int i = 0; i < n; ++i) {
    maps.push_back(std::make_unique<vision::SaliencyMap>(sc));
    maps.back()->on_event([&, i](const vision::SaliencyEvent& e) {
      SarEventRecord rec{e.t_s, i, e.json()};
      if (e.kind == vision::SaliencyEvent::Kind::Confirmed) {
        flights[i]->node().inject("sar.body_confirmed");  // the chart sees it at the next tick
        ++res.uavs[i].bodies_raised;
      } else {
        flights[i]->node().inject("sar.body_withdrawn");
      }
      res.events.push_back(rec);
      if (obs.event) obs.event(rec);
    });
  }

  const double rate = c.mission.control_rate_hz;
  const auto period = kernel::from_seconds(1.0 / rate);
  const long ticks_per_frame = std::max(1L, std::lround(rate / c.frame_rate_hz));
  const double frame_dt = ticks_per_frame / rate;
  const long max_ticks = std::lround(c.mission.max_time_s * rate);
  double estimate = 0;
  for (const auto& f : flights) estimate = std::max(estimate, f->estimate_s());
  res.min_separation_m = INFINITY;

  long tick = 0;
  // The per-step state for a ground station (SarObserver::step): failsafes and violations since the last step.
  const long ticks_per_step = std::max(1L, std::lround(obs.step_period_s * rate));
  std::vector<size_t> failsafes_seen(n, 0), violations_seen(n, 0);
  auto step_out = [&](double ts) {
    SarStep st;
    st.t_s = ts;
    for (int i = 0; i < n; ++i) {
      auto& node = flights[i]->node();
      const auto& s = node.state();
      SarUavStep u;
      u.id = i;
      u.sample.t_s = ts;
      u.sample.pos_ned_m = s.pos_ned_m, u.sample.vel_ned_mps = s.vel_ned_mps;
      u.sample.position = flights[i]->frame().to_geodetic(s.pos_ned_m);
      u.sample.position.alt_m = s.alt_m();
      u.sample.yaw_deg = s.yaw_rad * kDeg;
      u.sample.mode = node.mode();
      u.sample.on_ground = s.on_ground;
      u.battery_pct = node.vehicle().status().battery_pct;
      if (u.sample.mode == "scan") u.footprint = eyes.footprint(pose_of(s, flights[i]->frame(), c.scene.origin.alt_m));
      const auto& fs = node.failsafes().history();
      u.failsafes.assign(fs.begin() + static_cast<std::ptrdiff_t>(std::min(failsafes_seen[i], fs.size())), fs.end());
      failsafes_seen[i] = fs.size();
      const auto& vs = node.violations();
      u.violations.assign(vs.begin() + static_cast<std::ptrdiff_t>(std::min(violations_seen[i], vs.size())), vs.end());
      violations_seen[i] = vs.size();
      u.violation_count = node.violation_count();
      st.uavs.push_back(std::move(u));
    }
    obs.step(st);
  };
  std::atomic<bool> done{false};
  kernel::Executive exec;
  exec.add_loop({"sar.flight", rate, [&](kernel::Time, double dt) {
                   if (done.load()) return;
                   ++tick;
                   const kernel::Time t = period * tick;
                   const double ts = kernel::to_seconds(t);
                   bool all = true;
                   std::vector<Eigen::Vector3d> at(n);
                   for (int i = 0; i < n; ++i) {
                     all = flights[i]->tick(t, dt) && all;
                     const auto& s = flights[i]->node().state();
                     at[i] = Eigen::Vector3d(pad_en[i].x() + s.pos_ned_m.y(), pad_en[i].y() + s.pos_ned_m.x(), s.alt_m());
                   }
                   bool close = false;
                   for (int i = 0; i < n; ++i)
                     for (int j = i + 1; j < n; ++j) {
                       const double d = (at[i] - at[j]).norm();
                       if (d < res.min_separation_m) res.min_separation_m = d, res.min_separation_t_s = ts;
                       close = close || d < c.min_separation_m;
                     }
                   res.separation_violations += close;
                   for (int i = 0; i < n; ++i) {
                     // Frames while scanning, the UAVs' frames staggered over the frame period.
                     if ((tick + i * ticks_per_frame / n) % ticks_per_frame != 0) continue;
                     auto& node = flights[i]->node();
                     if (node.mode() != "scan") continue;
                     const double g = c.scene.origin.alt_m;
                     const auto truth = pose_of(node.state(), flights[i]->frame(), g);
                     auto believed = c.scene.thesis_noise ? pose_of(node.estimate(), flights[i]->frame(), g) : truth;
                     if (c.scene.thesis_noise) {  // attitude 1 deg, heading 2 deg, the PTU's 0.5 deg in pitch
                       believed.roll_deg += gauss(noise);
                       believed.pitch_deg += std::hypot(1.0, 0.5) * gauss(noise);
                       believed.yaw_deg += 2 * gauss(noise);
                     }
                     ++res.uavs[i].frames;
                     res.uavs[i].detections += eyes.frame(ts, frame_dt, truth, believed, *maps[i]);
                   }
                   if (obs.step && tick % ticks_per_step == 0) step_out(ts);
                   if (obs.progress && tick % std::lround(rate) == 0) {
                     std::string modes;
                     for (int i = 0; i < n; ++i) modes += (i ? " " : "") + flights[i]->node().mode();
                     obs.progress(ts, modes, std::min(0.99, ts / estimate));
                   }
                   if (all || tick >= max_ticks) done = true;
                 }});
  for (auto& f : flights) f->start();
  if (obs.step) step_out(0);
  exec.run_lockstep(clock, clock.now() + period * max_ticks, [&] { return done.load(); });
  if (obs.step && tick % ticks_per_step != 0) step_out(kernel::to_seconds(period * tick));  // the last state

  const kernel::Time end = period * tick;
  res.sim_time_s = kernel::to_seconds(end);
  res.all_landed = true;
  std::vector<SwathPath> swaths;
  for (int i = 0; i < n; ++i) {
    auto& u = res.uavs[i];
    u.flight = flights[i]->finish(end);
    res.all_landed = res.all_landed && u.flight.finished && u.flight.landed;
    SwathPath sp{{}, u.swath_m};
    for (const auto& s : u.flight.telemetry)
      if (s.mode == "scan") sp.path_en.emplace_back(pad_en[i].x() + s.pos_ned_m.y(), pad_en[i].y() + s.pos_ned_m.x());
    swaths.push_back(std::move(sp));
  }
  res.coverage = coverage_fraction(res.area_en, swaths);

  // One map: every UAV's merged in; each body credited to the UAV that saw it first.
  vision::SaliencyMap merged(sc);
  for (const auto& m : maps) merged.merge(*m, res.sim_time_s);
  merged.take_events();
  auto geo = nlohmann::json::parse(merged.geojson());
  std::vector<int> matched(c.scene.bodies.size(), -1);
  std::vector<std::pair<double, double>> truth;
  for (const auto& b : c.scene.bodies) {
    const auto e = scene_frame.to_enu(gis::LatLonAlt{b.lat_deg, b.lon_deg, c.scene.origin.alt_m});
    truth.emplace_back(e.e_m, e.n_m);
  }
  for (const auto& b : merged.bodies()) {
    SarFinding f;
    f.id = b.id, f.class_name = b.class_name, f.lat_deg = b.position.lat_deg, f.lon_deg = b.position.lon_deg;
    f.e_m = b.e_m, f.n_m = b.n_m, f.certainty = b.certainty(), f.is_body = b.confirmed, f.first_seen_t_s = b.first_seen_t_s;
    double first = INFINITY;
    for (int i = 0; i < n; ++i)
      for (const auto& ub : maps[i]->bodies())
        if (std::hypot(ub.e_m - b.e_m, ub.n_m - b.n_m) <= sc.merge_radius_m && ub.first_seen_t_s < first)
          first = ub.first_seen_t_s, f.uav = i;
    res.findings.push_back(f);
  }
  // Score: confirmed findings, most certain first, each takes the nearest unmatched scene body.
  std::vector<size_t> order;
  for (size_t k = 0; k < res.findings.size(); ++k)
    if (res.findings[k].is_body) order.push_back(k);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return res.findings[a].certainty > res.findings[b].certainty; });
  double err = 0;
  for (size_t k : order) {
    auto& f = res.findings[k];
    double best = kMatchRadiusM;
    for (size_t t = 0; t < truth.size(); ++t) {
      const double d = std::hypot(truth[t].first - f.e_m, truth[t].second - f.n_m);
      if (matched[t] < 0 && d <= best) best = d, f.truth = static_cast<int>(t);
    }
    if (f.truth >= 0) {
      matched[f.truth] = static_cast<int>(k), f.error_m = best, err += best, ++res.bodies_found;
    } else {
      ++res.false_positives;
    }
  }
  for (size_t t = 0; t < truth.size(); ++t)
    if (matched[t] < 0) res.missed.push_back(static_cast<int>(t));
  res.recall = truth.empty() ? 1.0 : static_cast<double>(res.bodies_found) / truth.size();
  res.precision = order.empty() ? 1.0 : static_cast<double>(res.bodies_found) / order.size();
  res.mean_error_m = res.bodies_found ? err / res.bodies_found : 0;
  for (auto& feature : geo["features"]) {
    const int id = feature["properties"]["id"].get<int>();
    for (const auto& f : res.findings)
      if (f.id == id) feature["properties"]["uav"] = f.uav;
  }
  res.saliency_geojson = geo.dump(1) + "\n";
  return res;
}

}  // namespace kestrel::tasks
