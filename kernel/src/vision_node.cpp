// The kernel's vision node: PTU pointing and, with a scene configured, the vision services
// (render, detect, geolocate, saliency) hosted for its chart (vision_node.hpp, nodes.hpp).
#include "kestrel/kernel/vision_node.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/kernel/exec/executive.hpp"
#include "kestrel/kernel/nodes.hpp"
#include "kestrel/kernel/sim/vehicle_params.hpp"

namespace kestrel::kernel {

namespace {
using nlohmann::json;

constexpr size_t kPoseValues = 17;

/// A body as the chart sees it (the `body(id)` function's value and the events' data).
hcsm::ValueMap body_value(const vision::Body& body) {
  return {{"id", hcsm::Value(body.id)},
          {"class", hcsm::Value(body.class_name)},
          {"lat", hcsm::Value(body.position.lat_deg)},
          {"lon", hcsm::Value(body.position.lon_deg)},
          {"certainty", hcsm::Value(body.certainty())}};
}

}  // namespace

VisionServicesConfig parse_vision_services(const json& v, const std::filesystem::path& file,
                                           const std::function<int(const std::string&)>& where) {
  auto fail = [&](const std::string& key, const std::string& msg) {
    throw sim::ConfigError(file.string() + ":" + std::to_string(where(key)) + ": " + msg);
  };
  auto num = [&](const json& x, const std::string& key, double lo, double hi) {
    auto text = [](double d) {
      std::ostringstream o;
      o << d;
      return o.str();
    };
    if (!x.is_number() || !(x.get<double>() >= lo && x.get<double>() <= hi))
      fail(key, "'vision." + key + "' must be a number in [" + text(lo) + ", " + text(hi) + "]");
    return x.get<double>();
  };
  auto path_of = [&](const json& x, const std::string& key) {
    if (!x.is_string() || x.get<std::string>().empty()) fail(key, "'vision." + key + "' must be a file name");
    std::filesystem::path p(x.get<std::string>());
    return p.is_relative() ? file.parent_path() / p : p;
  };
  VisionServicesConfig c;
  std::optional<std::uint64_t> seed;
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string& k = it.key();
    const json& x = it.value();
    if (k == "scene") {
      c.scene_file = path_of(x, k);
    } else if (k == "seed") {
      if (!x.is_number_unsigned()) fail(k, "'vision.seed' must be a non-negative integer");
      seed = x.get<std::uint64_t>();
    } else if (k == "camera") {
      if (x.is_string()) {
        const auto p = path_of(x, k);
        try {
          c.camera = vision::read_camera_yaml(p.string());
        } catch (const std::exception& e) {
          fail(k, std::string("'vision.camera': ") + e.what());
        }
        continue;
      }
      if (!x.is_object()) fail(k, "'vision.camera' must be a camera YAML file or {\"width_px\", \"height_px\", \"hfov_deg\"}");
      int w = 640, h = 512;
      double fov = 40;
      for (auto ci = x.begin(); ci != x.end(); ++ci) {
        const std::string ck = "camera." + ci.key();
        if (ci.key() == "width_px" || ci.key() == "height_px") {
          if (!ci.value().is_number_unsigned() || ci.value().get<std::uint64_t>() < 32 || ci.value().get<std::uint64_t>() > 4096)
            fail(ci.key(), "'vision." + ck + "' must be an integer in [32, 4096]");
          (ci.key() == "width_px" ? w : h) = static_cast<int>(ci.value().get<std::uint64_t>());
        } else if (ci.key() == "hfov_deg") {
          fov = num(ci.value(), ck, 1, 170);
        } else {
          fail(ci.key(), "unknown key 'vision." + ck + "' (expected width_px, height_px, hfov_deg)");
        }
      }
      c.camera = vision::CameraModel::from_fov("thermal", {w, h}, fov);
    } else if (k == "rate_hz") {
      c.rate_hz = num(x, k, 0.1, 25);
    } else if (k == "ground_alt_m") {
      c.ground_alt_m = num(x, k, -500, 9000);
    } else if (k == "geojson") {
      c.geojson = path_of(x, k);
      if (!std::filesystem::is_directory(c.geojson.parent_path()))
        fail(k, "'vision.geojson': no folder " + c.geojson.parent_path().string() + " to write the map in");
    } else if (k == "saliency") {
      if (!x.is_object()) fail(k, "'vision.saliency' must be an object");
      for (auto si = x.begin(); si != x.end(); ++si) {
        const std::string sk = "saliency." + si.key();
        if (si.key() == "merge_radius_m") c.merge_radius_m = num(si.value(), sk, 0.1, 100);
        else if (si.key() == "threshold") c.threshold = num(si.value(), sk, 0.01, 1);
        else if (si.key() == "min_observation_s") c.min_observation_s = num(si.value(), sk, 0, 600);
        else fail(si.key(), "unknown key 'vision." + sk + "' (expected merge_radius_m, threshold, min_observation_s)");
      }
    } else {
      fail(k, "unknown key 'vision." + k + "'");
    }
  }
  if (c.scene_file.empty()) fail("vision", "'vision' as an object needs \"scene\": a scene file (or write \"vision\": true)");
  if (!std::filesystem::is_regular_file(c.scene_file))
    fail("scene", "'vision.scene': cannot read the scene file " + c.scene_file.string());
  try {
    c.scene = vision::read_scene_json(c.scene_file.string());
  } catch (const std::exception& e) {
    fail("scene", std::string("'vision.scene': ") + e.what());
  }
  if (seed) c.scene.seed = *seed;
  return c;
}

std::vector<double> vision_pose_values(const VisionPoseSample& s) {
  const auto& b = s.believed;
  const auto& t = s.truth;
  return {s.t_s,
          b.position.lat_deg, b.position.lon_deg, b.position.alt_m, b.roll_deg, b.pitch_deg, b.yaw_deg,
          t.position.lat_deg, t.position.lon_deg, t.position.alt_m, t.roll_deg, t.pitch_deg, t.yaw_deg,
          s.pan_deg, s.tilt_deg, s.on_ground ? 1.0 : 0.0, s.alt_m};
}

std::optional<VisionPoseSample> vision_pose_from(const std::vector<double>& v) {
  if (v.size() != kPoseValues) return std::nullopt;
  for (double x : v)
    if (!std::isfinite(x)) return std::nullopt;
  VisionPoseSample s;
  s.t_s = v[0];
  s.believed = {{v[1], v[2], v[3]}, v[4], v[5], v[6]};
  s.truth = {{v[7], v[8], v[9]}, v[10], v[11], v[12]};
  s.pan_deg = v[13], s.tilt_deg = v[14], s.on_ground = v[15] > 0.5, s.alt_m = v[16];
  if (!gis::is_valid(s.believed.position) || !gis::is_valid(s.truth.position)) return std::nullopt;
  return s;
}

VisionServices::VisionServices(const VisionServicesConfig& config)
    : cfg_(config),
      renderer_(config.scene),
      ground_alt_m_(config.ground_alt_m.value_or(config.scene.origin.alt_m)),
      map_([&] {
        vision::SaliencyConfig sc;
        sc.origin = config.scene.origin;
        sc.merge_radius_m = config.merge_radius_m;
        sc.threshold = config.threshold;
        sc.min_observation_s = config.min_observation_s;
        return sc;
      }()) {
  camera_ = renderer_.add_camera(cfg_.camera, vision::Band::Thermal, effects_);
}

bool VisionServices::frame(double t_s, double dt_s, const VisionPoseSample& pose) {
  // The kernel's PTU tilt is negative below the horizon; vision's is the angle below it (90 = nadir).
  const vision::PtuAngles ptu{pose.pan_deg, -pose.tilt_deg};
  if (pose.on_ground || std::abs(ptu.tilt_deg - 90) > cfg_.nadir_tolerance_deg) return false;
  const auto& cam = renderer_.camera(camera_);
  renderer_.render(camera_, pose.truth, ptu, t_s, grey_);
  vision::thermal_to_celsius(grey_, effects_, celsius_);
  const double height = std::max(1.0, pose.believed.position.alt_m - ground_alt_m_);
  const auto px = vision::detect_bodies(celsius_, height, cam.hfov_deg(), cfg_.filter);
  const gis::FlatGround ground(ground_alt_m_);
  auto f = vision::make_saliency_frame(cam, vision::camera_pose(cam, pose.believed, ptu), ground, px, t_s, dt_s);
  vision::shrink_footprint(f, cam, height, ground_alt_m_, cfg_.filter);
  map_.update(f);
  ++frames_;
  detections_ += static_cast<long>(px.size());
  return true;
}

void run_vision_node(const KernelConfig& c, std::unique_ptr<link::Transport> to_flight, const std::atomic<bool>& stop,
                     const NodeLog& log) {
  link::LinkOptions lo;
  lo.heartbeat_period_s = c.heartbeat_s;
  link::Link fl("flight", std::move(to_flight), lo);
  std::optional<VisionServices> services;
  if (c.vision_services) services.emplace(*c.vision_services);
  bool scanning = false;
  double now_s = 0, last_frame_s = -1;
  std::optional<VisionPoseSample> pose;
  // The map as GeoJSON, atomically; a failure (disk full, folder gone) is logged, never thrown at
  // the chart or out of the node.
  auto write_map = [&]() {
    if (!services || c.vision_services->geojson.empty()) return false;
    const std::string path = c.vision_services->geojson.string();
    try {
      services->map().write_geojson(path);
    } catch (const std::exception& e) {
      log(json{{"node", "vision"}, {"t", now_s}, {"event", "map_not_written"}, {"path", path}, {"error", e.what()}}.dump());
      return false;
    }
    log(json{{"node", "vision"}, {"t", now_s}, {"event", "map_written"}, {"path", path},
             {"bodies", services->map().bodies().size()}}
            .dump());
    return true;
  };
  hcsm::HostBindings b;
  b.function("point_ptu", [&fl](std::span<const hcsm::Value> a) {
    if (a.size() == 2 && a[0].is_number() && a[1].is_number())
      fl.send_sample("ptu.cmd", 0, {a[0].as_double(), a[1].as_double()});
    return hcsm::Value(true);
  });
  // The services for the chart: scanning on and off (false without a scene), the bodies, the map.
  b.function("start_scan", [&](std::span<const hcsm::Value>) {
    scanning = services.has_value();
    last_frame_s = -1;
    return hcsm::Value(scanning);
  }, 0);
  b.function("stop_scan", [&](std::span<const hcsm::Value>) {
    const bool was = scanning;
    scanning = false;
    if (was) write_map();
    return hcsm::Value(was);
  }, 0);
  b.function("bodies_confirmed", [&](std::span<const hcsm::Value>) {
    int64_t n = 0;
    if (services)
      for (const auto& body : services->map().bodies()) n += body.confirmed;
    return hcsm::Value(n);
  }, 0);
  b.function("body", [&](std::span<const hcsm::Value> a) {
    if (!services || a.empty() || !a[0].is_number()) return hcsm::Value();
    for (const auto& body : services->map().bodies())
      if (body.id == static_cast<int>(a[0].as_double())) {
        auto v = body_value(body);
        v.emplace_back("confirmed", hcsm::Value(body.confirmed));
        return hcsm::Value(std::move(v));
      }
    return hcsm::Value();
  }, 1);
  b.function("write_map", [&](std::span<const hcsm::Value>) { return hcsm::Value(write_map()); }, 0);
  hcsm::LoadOptions lo_chart;
  lo_chart.bindings = &b;
  auto chart = hcsm::load_chart(c.chart_dir / "vision_node.scxml", lo_chart);
  // The chart's <log> lines go to the operator log.
  struct LogSink : hcsm::TraceSink {
    const NodeLog* log;
    void macrostep(const hcsm::MacrostepRecord& r) override {
      for (const auto& l : r.logs)
        (*log)(json{{"node", "vision"}, {"t", std::chrono::duration<double>(r.t).count()}, {"chart", l},
                    {"states", r.configuration}}
                   .dump());
    }
  } sink;
  sink.log = &log;
  hcsm::InterpreterOptions io;
  io.trace = &sink;
  hcsm::Interpreter interp(chart, io);
  struct Handler : link::LinkHandler {
    hcsm::Interpreter* interp;
    const NodeLog* log;
    std::optional<VisionPoseSample>* pose;
    std::optional<bool> on_ground;
    void on_sample(const link::SampleMsg& s) override {
      if (s.name != "vision.pose") return;
      auto p = vision_pose_from(s.values);
      if (!p) return;
      if (on_ground != p->on_ground) interp->enqueue({p->on_ground ? "flight.landed" : "flight.airborne", hcsm::Value()});
      on_ground = p->on_ground;
      *pose = std::move(p);
    }
    void on_state(link::LinkState st) override {
      bool up = st == link::LinkState::kUp;
      interp->enqueue({up ? "link.flight_up" : "link.flight_lost", hcsm::Value()});
      (*log)(std::string("{\"node\":\"vision\",\"event\":\"link.flight_") + (up ? "up" : "lost") + "\"}");
      if (!up) on_ground.reset(), pose->reset();
    }
  } h;
  h.interp = &interp, h.log = &log, h.pose = &pose;
  // One frame at the camera's rate while scanning; its confirmed bodies become chart events, go to
  // the flight node (and on to the deliberative node) and to the log.
  auto process = [&](double t) {
    if (!services || !scanning || !pose) return;
    const double period = 1.0 / c.vision_services->rate_hz;
    if (last_frame_s >= 0 && t - last_frame_s < period - 1e-9) return;
    const double dt = last_frame_s < 0 ? period : std::min(t - last_frame_s, 2 * period);
    last_frame_s = t;
    services->frame(t, dt, *pose);
    for (const auto& e : services->map().take_events()) {
      const bool confirmed = e.kind == vision::SaliencyEvent::Kind::Confirmed;
      const std::string name = confirmed ? "vision.body_confirmed" : "vision.body_withdrawn";
      interp.enqueue({name, hcsm::Value(body_value(e.body))});
      fl.send_event(name, e.json());
      log(json{{"node", "vision"}, {"t", t}, {"event", name}, {"body", json::parse(e.json())}}.dump());
    }
  };
  Executive exec;
  exec.add_loop({"vision", 25, [&](Time now, double) {
                   now_s = to_seconds(now);
                   fl.poll(now, h);
                   process(now_s);
                   interp.step(now);
                 }});
  ScaledClock clock(c.speed);
  interp.start(clock.now());
  exec.run_realtime(clock, stop);
  if (services) {
    write_map();
    log(json{{"node", "vision"}, {"t", now_s}, {"event", "stopped"}, {"frames", services->frames()},
             {"detections", services->detections()}, {"bodies", services->map().bodies().size()}}
            .dump());
  }
}

}  // namespace kestrel::kernel
