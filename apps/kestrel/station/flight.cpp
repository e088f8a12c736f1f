// The station's flight (station.hpp): the default search-and-rescue mission on a worker thread, in
// lockstep on a virtual clock, paced to StationConfig::speed; every step becomes one telemetry
// message, every confirmation, failsafe and violation an event, pushed to the viewers' outboxes.
#include <algorithm>
#include <cmath>

#include "kestrel/kernel/clock.hpp"
#include "kestrel/tasks/coverage.hpp"
#include "station_internal.hpp"

namespace kestrel::station {

using nlohmann::json;

namespace {

struct Stopped {};  // thrown from the step hook to abandon a flight when the station closes

}  // namespace

CoverageGrid::CoverageGrid(const std::vector<gis::LatLonAlt>& area) : frame_(area.front()) {
  std::vector<Eigen::Vector2d> en;
  double x1 = -1e18, y1 = -1e18;
  x0_ = y0_ = 1e18;
  for (const auto& p : area) {
    const auto e = frame_.to_enu(p);
    en.emplace_back(e.e_m, e.n_m);
    x0_ = std::min(x0_, e.e_m), y0_ = std::min(y0_, e.n_m), x1 = std::max(x1, e.e_m), y1 = std::max(y1, e.n_m);
  }
  cell_ = std::max(1.0, std::sqrt((x1 - x0_) * (y1 - y0_) / 250000.0));
  nx_ = std::max(1, static_cast<int>(std::ceil((x1 - x0_) / cell_)));
  ny_ = std::max(1, static_cast<int>(std::ceil((y1 - y0_) / cell_)));
  cells_.assign(static_cast<size_t>(nx_) * ny_, -1);
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i)
      if (tasks::point_in_polygon(en, {x0_ + (i + 0.5) * cell_, y0_ + (j + 0.5) * cell_})) {
        cells_[static_cast<size_t>(j) * nx_ + i] = 0;
        ++inside_;
      }
}

void CoverageGrid::mark(const std::vector<gis::LatLonAlt>& footprint) {
  if (footprint.size() < 3) return;
  std::vector<Eigen::Vector2d> en;
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  for (const auto& p : footprint) {
    const auto e = frame_.to_enu(p);
    en.emplace_back(e.e_m, e.n_m);
    x0 = std::min(x0, e.e_m), y0 = std::min(y0, e.n_m), x1 = std::max(x1, e.e_m), y1 = std::max(y1, e.n_m);
  }
  const int i0 = std::max(0, static_cast<int>(std::floor((x0 - x0_) / cell_)));
  const int i1 = std::min(nx_ - 1, static_cast<int>(std::floor((x1 - x0_) / cell_)));
  const int j0 = std::max(0, static_cast<int>(std::floor((y0 - y0_) / cell_)));
  const int j1 = std::min(ny_ - 1, static_cast<int>(std::floor((y1 - y0_) / cell_)));
  for (int j = j0; j <= j1; ++j)
    for (int i = i0; i <= i1; ++i) {
      auto& c = cells_[static_cast<size_t>(j) * nx_ + i];
      if (c == 0 && tasks::point_in_polygon(en, {x0_ + (i + 0.5) * cell_, y0_ + (j + 0.5) * cell_})) c = 1, ++seen_;
    }
}

void Station::fly(int run, std::shared_ptr<const void> holder) {
  const auto& [c, speed] = *std::static_pointer_cast<const std::pair<tasks::SarConfig, double>>(holder);
  const double cpu0 = cfg_.thread_cpu_s ? cfg_.thread_cpu_s() : 0;
  auto send = [&](json j, bool telemetry) {
    j["run"] = run;
    j["wall_ms"] = cfg_.wall_ms();
    publish(std::make_shared<const std::string>(json_text(j)), telemetry);
  };
  auto event = [&](json e) {
    e["type"] = "event";
    {
      std::lock_guard lock(live_m_);
      live_->events.push_back(e);
      if (live_->events.size() > kMaxEvents) live_->events.erase(live_->events.begin());
      if (e.contains("id") && e.value("kind", "").rfind("body_", 0) == 0) live_->bodies[std::to_string(e["uav"].get<int>()) + "-" + std::to_string(e["id"].get<int>())] = e;  // ids are per UAV's map
    }
    send(std::move(e), false);
  };
  CoverageGrid coverage(c.mission.area.vertices);
  event({{"kind", "run_started"}, {"t", 0.0}, {"uav", nullptr}, {"uavs", c.uavs}, {"source", c.mission.area.source}});

  tasks::SarObserver obs;
  obs.step_period_s = cfg_.step_period_s;
  const double wall0 = cfg_.steady_s();
  const double speed_x = speed;  // a plain variable: clang 14 cannot capture a structured binding
  auto pace = [&](double t_s) {  // simulated time runs `speed_x` times the wall's
    if (speed_x <= 0) return;
    const double ahead = wall0 + t_s / speed_x - cfg_.steady_s();
    if (ahead > 0) cfg_.sleep_s(std::min(ahead, 1.0));
  };
  obs.event = [&](const tasks::SarEventRecord& r) {
    json e = json::parse(r.json);
    e["kind"] = e["event"];
    e.erase("event");
    e["uav"] = r.uav;
    event(std::move(e));
  };
  // Between two messages: each UAV's trail points, and a footprint about every simulated second.
  std::vector<json> trail(c.uavs, json::array()), swath(c.uavs, json::array());
  double last_publish = -1e18;
  const long steps_per_swath = std::max(1L, std::lround(1.0 / cfg_.step_period_s));
  long step_no = 0;
  obs.step = [&](const tasks::SarStep& s) {
    if (stop_.load()) throw Stopped{};
    const bool swath_step = step_no++ % steps_per_swath == 0;
    json uavs = json::array();
    for (const auto& u : s.uavs) {
      coverage.mark(u.footprint);
      trail[u.id].push_back({u.sample.position.lat_deg, u.sample.position.lon_deg});
      if (swath_step && u.footprint.size() >= 3) swath[u.id].push_back(latlon_array(u.footprint));
      json e = {{"id", u.id},
                {"lat", u.sample.position.lat_deg},
                {"lon", u.sample.position.lon_deg},
                {"alt", u.sample.position.alt_m},
                {"yaw", u.sample.yaw_deg},
                {"speed", std::hypot(u.sample.vel_ned_mps.x(), u.sample.vel_ned_mps.y())},
                {"mode", u.sample.mode},
                {"on_ground", u.sample.on_ground},
                {"battery", u.battery_pct ? json(*u.battery_pct) : json(nullptr)},
                {"footprint", latlon_array(u.footprint)},
                {"violations", u.violation_count}};
      for (const auto& [t, name] : u.failsafes) event({{"kind", "failsafe"}, {"t", t}, {"uav", u.id}, {"name", name}});
      for (const auto& v : u.violations) event({{"kind", "violation"}, {"t", v.t_s}, {"uav", u.id}, {"rule", v.rule}});
      uavs.push_back(std::move(e));
    }
    const double wall = cfg_.steady_s();
    const bool last_step = s.uavs.size() && s.uavs[0].sample.on_ground && s.uavs.back().sample.on_ground && s.t_s > 1;
    if (wall - last_publish < cfg_.publish_interval_s && !last_step) {
      std::lock_guard lock(live_m_);
      for (size_t i = 0; i < s.uavs.size() && i < live_->uavs.size(); ++i) {  // kept for the snapshot
        live_->uavs[i].trail.push_back({s.uavs[i].sample.position.lat_deg, s.uavs[i].sample.position.lon_deg});
        for (const auto& [t, name] : s.uavs[i].failsafes) live_->uavs[i].failsafes.push_back(name);
      }
      return pace(s.t_s);
    }
    last_publish = wall;
    for (size_t i = 0; i < uavs.size(); ++i) {
      uavs[i]["trail"] = std::exchange(trail[i], json::array());
      uavs[i]["swath"] = std::exchange(swath[i], json::array());
    }
    json m = {{"type", "telemetry"}, {"t", s.t_s}, {"coverage", coverage.fraction()}, {"uavs", uavs}};
    {
      std::lock_guard lock(live_m_);
      m["seq"] = ++live_->seq;
      live_->t_s = s.t_s;
      live_->coverage = coverage.fraction();
      for (size_t i = 0; i < s.uavs.size() && i < live_->uavs.size(); ++i) {
        auto& u = live_->uavs[i];
        u.last = m["uavs"][i];
        u.last.erase("trail");
        u.last.erase("swath");
        u.trail.push_back({s.uavs[i].sample.position.lat_deg, s.uavs[i].sample.position.lon_deg});
        for (const auto& [t, name] : s.uavs[i].failsafes) u.failsafes.push_back(name);
        u.violations = s.uavs[i].violation_count;
      }
    }
    send(std::move(m), true);
    pace(s.t_s);
  };

  json result;
  try {
    kernel::VirtualClock clock;
    const auto r = tasks::run_sar_mission(c, clock, obs);
    result = {{"all_landed", r.all_landed}, {"bodies_found", r.bodies_found}, {"bodies", c.scene.bodies.size()},
              {"false_positives", r.false_positives}, {"coverage", r.coverage}, {"sim_time_s", r.sim_time_s},
              {"min_separation_m", r.min_separation_m}};
    json landing = json::array();
    for (const auto& u : r.uavs) landing.push_back(u.flight.landing_error_m);
    result["landing_error_m"] = landing;
  } catch (const Stopped&) {
    result = {{"error", "the station closed during the flight"}};
  } catch (const std::exception& e) {
    result = {{"error", e.what()}};
  }
  double t_end;
  {
    std::lock_guard lock(live_m_);
    live_->result = result;
    t_end = live_->t_s;
  }
  event({{"kind", "run_finished"}, {"t", t_end}, {"uav", nullptr}, {"result", result}});
  if (cfg_.thread_cpu_s) flight_cpu_s_ = cfg_.thread_cpu_s() - cpu0;
  running_ = false;
}

}  // namespace kestrel::station
