// The kernel's vision node hosting the vision services: its config (a scene file relative to the
// kernel config, errors with file and line), the services on their own (render, detect, geolocate,
// saliency; deterministic), and the three nodes as threads over in-memory links with the vehicle
// flown over three people, a body-hot warm patch and a car through the flight command server.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/kernel/link/link.hpp"
#include "kestrel/kernel/nodes.hpp"
#include "kestrel/kernel/vision_node.hpp"
#include "server_test_client.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace kestrel;
using kernel::VisionServicesConfig;

namespace {

const fs::path kData = fs::path(KESTREL_SOURCE_DIR) / "tests/kernel/data";
const fs::path kCharts = fs::path(KESTREL_SOURCE_DIR) / "kernel/charts";
const fs::path kVehicle = fs::path(KESTREL_SOURCE_DIR) / "examples/vehicles/quadrotor.json";

/// A fresh folder under the build tree for one test's files.
fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(KESTREL_BINARY_DIR) / "tests/kernel/vision_node" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

/// The fixture scene's people, warm patch and car (tests/kernel/data/vision_scene.json), east/north metres.
struct Truth {
  std::vector<std::pair<double, double>> people{{2, 25}, {-3, 50}, {4, 75}};
  std::vector<std::pair<double, double>> not_bodies{{-2, 100}, {3, 122}};  // warm patch, car
};

/// A kernel config over the fixture scene; `vision` is the "vision" value.
std::string kernel_config(const std::string& vision, double speed = 1) {
  return "{\n  \"vehicle\": " + json(kVehicle.string()).dump() + ",\n  \"home\": [58.3950, 15.5780],\n  \"speed\": " +
         json(speed).dump() + ",\n  \"processes\": false,\n  \"server\": {\"port\": 0, \"token\": \"k\"},\n  \"vision\": " +
         vision + "\n}\n";
}

std::string scene_vision(const fs::path& dir, const std::string& extra = "") {
  fs::copy_file(kData / "vision_scene.json", dir / "scene.json", fs::copy_options::overwrite_existing);
  return "{\"scene\": \"scene.json\", \"camera\": {\"width_px\": 320, \"height_px\": 256, \"hfov_deg\": 50},\n"
         "             \"rate_hz\": 5, \"geojson\": \"bodies.geojson\"" + extra + "}";
}

std::string error_of(const fs::path& cfg) {
  try {
    kernel::load_kernel_config(cfg, kCharts);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

/// (east, north) of a WGS84 point in the scene's frame.
std::pair<double, double> en_of(const gis::LocalFrame& f, double lat, double lon) {
  const auto e = f.to_enu({lat, lon, 0});
  return {e.e_m, e.n_m};
}

double dist(std::pair<double, double> a, std::pair<double, double> b) {
  return std::hypot(a.first - b.first, a.second - b.second);
}

}  // namespace

TEST(VisionNodeConfig, ASceneFileIsReadRelativeToTheConfigAndVisionTrueStillWorks) {
  const auto d = scratch("config_ok");
  write(d / "k.json", kernel_config(scene_vision(d, ", \"seed\": 9, \"ground_alt_m\": 1.5, \"saliency\": {\"threshold\": 0.6}")));
  const auto c = kernel::load_kernel_config(d / "k.json", kCharts);
  ASSERT_TRUE(c.vision && c.vision_services);
  const auto& v = *c.vision_services;
  EXPECT_EQ(v.scene.objects.size(), 5u);
  EXPECT_EQ(v.scene.seed, 9u);  // the config's seed overrides the scene's
  EXPECT_EQ(v.camera.image_size(), cv::Size(320, 256));
  EXPECT_NEAR(v.camera.hfov_deg(), 50, 1e-9);
  EXPECT_DOUBLE_EQ(v.rate_hz, 5);
  EXPECT_DOUBLE_EQ(v.ground_alt_m.value_or(-1), 1.5);
  EXPECT_DOUBLE_EQ(v.threshold, 0.6);
  EXPECT_EQ(v.geojson, d / "bodies.geojson");

  write(d / "plain.json", kernel_config("true"));
  const auto p = kernel::load_kernel_config(d / "plain.json", kCharts);
  EXPECT_TRUE(p.vision);
  EXPECT_FALSE(p.vision_services);
  write(d / "off.json", kernel_config("false"));
  EXPECT_FALSE(kernel::load_kernel_config(d / "off.json", kCharts).vision);
  // A camera from its OpenCV YAML (calibrated intrinsics, kestrel vision calibrate's output).
  vision::write_camera_yaml((d / "cam.yaml").string(), vision::CameraModel::from_fov("thermal", {400, 300}, 35));
  write(d / "yaml.json", kernel_config("{\"scene\": \"scene.json\", \"camera\": \"cam.yaml\"}"));
  const auto y = kernel::load_kernel_config(d / "yaml.json", kCharts);
  EXPECT_EQ(y.vision_services->camera.image_size(), cv::Size(400, 300));
  EXPECT_NEAR(y.vision_services->camera.hfov_deg(), 35, 1e-6);
  write(d / "cam.yaml", "not a camera");
  EXPECT_EQ(error_of(d / "yaml.json").rfind((d / "yaml.json").string() + ":7: 'vision.camera': ", 0), 0u)
      << error_of(d / "yaml.json");
  // The shipped example with the services.
  const auto ex = kernel::load_kernel_config(fs::path(KESTREL_SOURCE_DIR) / "examples/kernel/vision.json", kCharts);
  ASSERT_TRUE(ex.vision_services);
  EXPECT_EQ(ex.vision_services->camera.image_size(), cv::Size(640, 512));
  EXPECT_FALSE(ex.vision_services->scene.objects.empty());
}

TEST(VisionNodeConfig, BadVisionInputIsAnErrorNamingTheFileAndTheLine) {
  const auto d = scratch("config_bad");
  const std::string k = (d / "k.json").string();
  // "vision" is on line 7 of kernel_config's text; the scene key on the same line.
  write(k, kernel_config("{\"scene\": \"nowhere.json\"}"));
  EXPECT_EQ(error_of(k), k + ":7: 'vision.scene': cannot read the scene file " + (d / "nowhere.json").string());

  write(d / "bad_scene.json", R"({"origin": [58.395, 15.578, 0], "objects": [{"kind": "unicorn", "e_m": 1, "n_m": 2}]})");
  write(k, kernel_config("{\"scene\": \"bad_scene.json\"}"));
  const std::string bad = error_of(k);
  EXPECT_EQ(bad.rfind(k + ":7: 'vision.scene': ", 0), 0u) << bad;
  EXPECT_NE(bad.find("bad_scene.json"), std::string::npos) << bad;
  EXPECT_NE(bad.find("unicorn"), std::string::npos) << bad;

  write(d / "broken.json", "{\"origin\": [58.395, 15.578, 0], \"objects\": [");
  write(k, kernel_config("{\"scene\": \"broken.json\"}"));
  EXPECT_NE(error_of(k).find("broken.json"), std::string::npos) << error_of(k);

  write(k, kernel_config(scene_vision(d, ",\n  \"fov\": 3")));
  EXPECT_EQ(error_of(k), k + ":9: unknown key 'vision.fov'");
  write(k, kernel_config(scene_vision(d, ", \"rate_hz\": 100")));
  EXPECT_NE(error_of(k).find("'vision.rate_hz' must be a number in [0.1, 25]"), std::string::npos) << error_of(k);
  write(k, kernel_config("{\"scene\": \"scene.json\", \"camera\": {\"width_px\": 8}}"));
  EXPECT_NE(error_of(k).find("'vision.camera.width_px' must be an integer in [32, 4096]"), std::string::npos);
  write(k, kernel_config("{\"seed\": 3}"));
  EXPECT_NE(error_of(k).find("needs \"scene\""), std::string::npos) << error_of(k);
  write(k, kernel_config("{\"scene\": \"scene.json\", \"geojson\": \"no/such/folder/map.geojson\"}"));
  EXPECT_NE(error_of(k).find("'vision.geojson': no folder " + (d / "no/such/folder").string()), std::string::npos)
      << error_of(k);
  write(k, kernel_config("\"yes\""));
  EXPECT_EQ(error_of(k), k + ":7: 'vision' must be true or false or an object {\"scene\": ...}");
}

TEST(VisionNodePose, TheSampleCrossesTheLinkAndNonsenseIsDropped) {
  kernel::VisionPoseSample s;
  s.t_s = 3.5, s.believed = {{58.4, 15.6, 30}, 1, 2, 3}, s.truth = {{58.41, 15.61, 31}, 4, 5, 6};
  s.pan_deg = 7, s.tilt_deg = -88, s.on_ground = false, s.alt_m = 30;
  const auto back = kernel::vision_pose_from(kernel::vision_pose_values(s));
  ASSERT_TRUE(back);
  EXPECT_EQ(kernel::vision_pose_values(*back), kernel::vision_pose_values(s));
  auto v = kernel::vision_pose_values(s);
  v[1] = std::nan("");
  EXPECT_FALSE(kernel::vision_pose_from(v));
  v = kernel::vision_pose_values(s);
  v[2] = 400;  // longitude out of range
  EXPECT_FALSE(kernel::vision_pose_from(v));
  v.pop_back();
  EXPECT_FALSE(kernel::vision_pose_from(v));
}

namespace {

/// The services flown straight north over the scene at 20 m, 5 m/s, one frame per 0.2 s.
std::vector<vision::Body> fly_services(const VisionServicesConfig& cfg, long* frames = nullptr) {
  kernel::VisionServices s(cfg);
  const gis::LocalFrame f(cfg.scene.origin);
  for (int k = 0; k <= 140 * 5 / 5; ++k) {
    kernel::VisionPoseSample p;
    p.t_s = k * 0.2;
    const auto g = f.to_geodetic(gis::Enu{0, k * 1.0, 20});
    p.believed = p.truth = {g, 0, 0, 0};
    p.tilt_deg = -90, p.on_ground = false, p.alt_m = 20;
    s.frame(p.t_s, 0.2, p);
  }
  if (frames) *frames = s.frames();
  return s.map().bodies();
}

}  // namespace

TEST(VisionServices, EachPersonIsConfirmedOnceWhereItIsAndThePatchAndTheCarAreNot) {
  const auto d = scratch("services");
  write(d / "k.json", kernel_config(scene_vision(d)));
  const auto c = kernel::load_kernel_config(d / "k.json", kCharts);
  long frames = 0;
  const auto bodies = fly_services(*c.vision_services, &frames);
  EXPECT_EQ(frames, 141);
  const gis::LocalFrame f(c.vision_services->scene.origin);
  const Truth truth;
  for (const auto& person : truth.people) {
    int near = 0;
    for (const auto& b : bodies)
      if (b.confirmed && dist(en_of(f, b.position.lat_deg, b.position.lon_deg), person) < 2) ++near;
    EXPECT_EQ(near, 1) << "person at " << person.first << ", " << person.second;
  }
  for (const auto& b : bodies) {
    if (!b.confirmed) continue;
    for (const auto& other : truth.not_bodies)
      EXPECT_GT(dist(en_of(f, b.position.lat_deg, b.position.lon_deg), other), 5) << "a body at the patch or the car";
  }
  // Deterministic: the same seed and poses give the same map, bit for bit.
  const auto again = fly_services(*c.vision_services);
  ASSERT_EQ(again.size(), bodies.size());
  for (size_t i = 0; i < bodies.size(); ++i) {
    EXPECT_EQ(again[i].position.lat_deg, bodies[i].position.lat_deg);
    EXPECT_EQ(again[i].t_body_s, bodies[i].t_body_s);
  }
  // The PTU not pointing down: no frame is processed (the detector's sizes assume a nadir view).
  kernel::VisionServices s(*c.vision_services);
  kernel::VisionPoseSample p;
  p.believed = p.truth = {f.to_geodetic(gis::Enu{0, 25, 20}), 0, 0, 0};
  p.on_ground = false, p.tilt_deg = -45;
  EXPECT_FALSE(s.frame(0, 0.2, p));
  p.tilt_deg = -90;
  EXPECT_TRUE(s.frame(0, 0.2, p));
}

namespace {

/// Lines the nodes log, collected across their threads.
struct Lines {
  std::mutex mu;
  std::vector<json> all;
  void add(const std::string& l) {
    std::lock_guard lk(mu);
    all.push_back(json::parse(l));
  }
  std::vector<json> copy() {
    std::lock_guard lk(mu);
    return all;
  }
  std::optional<json> find(const std::function<bool(const json&)>& pred) {
    for (const auto& j : copy())
      if (pred(j)) return j;
    return std::nullopt;
  }
};

/// Sends a command and waits for its final reply ("done", "failed", "rejected"); "" on timeout.
std::string command(kernel::testing::Client& c, int id, json cmd, int timeout_ms) {
  cmd["id"] = id;
  c.send(cmd.dump());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    const std::string l = c.line(500);
    if (l.empty()) continue;
    const json r = json::parse(l, nullptr, false);
    if (r.is_object() && r.value("id", -1) == id && r.value("status", "") != "accepted") return r.value("status", "");
  }
  return "";
}

}  // namespace

TEST(VisionNode, ThreeThreadNodesOverInMemoryLinksConfirmEachPersonOnceAndWriteTheMap) {
  const auto d = scratch("threads");
  write(d / "k.json", kernel_config(scene_vision(d), 5));
  const auto cfg = kernel::load_kernel_config(d / "k.json", kCharts);
  Lines lines;
  const kernel::NodeLog log = [&](const std::string& l) { lines.add(l); };
  std::atomic<bool> stop{false};
  auto dv = kernel::link::make_local_pair();
  auto fv = kernel::link::make_local_pair();
  std::thread flight([&] { kernel::run_flight_node(cfg, std::move(dv.a), std::move(fv.a), stop, log); });
  std::thread delib([&] { kernel::run_deliberative_node(cfg, std::move(dv.b), stop, log); });
  std::thread vis([&] { kernel::run_vision_node(cfg, std::move(fv.b), stop, log); });
  std::optional<json> listening;
  for (int i = 0; i < 200 && !listening; ++i) {
    listening = lines.find([](const json& j) { return j.value("node", "") == "deliberative" && j.contains("port"); });
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE(listening);
  for (int i = 0; i < 200 && !lines.find([](const json& j) { return j.value("event", "") == "link.flight_up"; }); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  {
    kernel::testing::Client c(static_cast<uint16_t>((*listening)["port"].get<int>()));
    c.send(R"({"auth":"k"})");
    EXPECT_EQ(c.line(), R"({"ok":true})");
    EXPECT_EQ(command(c, 1, {{"cmd", "takeoff"}, {"alt_m", 20}}, 20000), "done");
    EXPECT_EQ(command(c, 2, {{"cmd", "goto"}, {"lat", 58.3950 + 140 / 111320.0}, {"lon", 15.5780}, {"alt_m", 20},
                             {"speed_mps", 5}},
                      30000),
              "done");
    EXPECT_EQ(command(c, 3, {{"cmd", "land"}}, 20000), "done");
    // The vision node sees the landing 0.04 s (one pose sample) later and stops the scan.
    for (int i = 0; i < 100 && !lines.find([](const json& j) { return j.value("event", "") == "map_written"; }); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  stop = true;
  flight.join(), delib.join(), vis.join();

  const auto all = lines.copy();
  const gis::LocalFrame f(cfg.vision_services->scene.origin);
  const Truth truth;
  // What the operator sees: the deliberative node's lines, each person once near its place, nothing
  // at the patch or the car.
  std::vector<json> delib_bodies, chart_logs;
  for (const auto& j : all) {
    if (j.value("node", "") == "deliberative" && j.value("event", "") == "vision.body_confirmed") delib_bodies.push_back(j["body"]);
    if (j.value("node", "") == "vision" && j.contains("chart")) chart_logs.push_back(j);
  }
  for (const auto& person : truth.people) {
    int near = 0;
    for (const auto& b : delib_bodies)
      if (dist(en_of(f, b["lat"], b["lon"]), person) < 3) ++near;
    EXPECT_EQ(near, 1) << "person at " << person.first << ", " << person.second;
  }
  EXPECT_EQ(delib_bodies.size(), truth.people.size());
  for (const auto& b : delib_bodies) {
    EXPECT_EQ(b["class"], "person");
    EXPECT_GE(b["certainty"].get<double>(), cfg.vision_services->threshold);
  }
  // The chart saw every event while scanning (its <log> in the vision_node.scxml transition).
  ASSERT_EQ(chart_logs.size(), delib_bodies.size());
  for (size_t i = 0; i < chart_logs.size(); ++i) {
    EXPECT_EQ(chart_logs[i]["states"], json::array({"scanning"}));
    const std::string text = chart_logs[i]["chart"];
    EXPECT_NE(text.find("body " + std::to_string(delib_bodies[i]["id"].get<int>()) + " confirmed"), std::string::npos) << text;
    EXPECT_NE(text.find(std::to_string(i + 1) + " so far"), std::string::npos) << text;
  }
  // The map as GeoJSON Points: the three people are bodies; nothing confirmed at the patch or the car.
  std::ifstream in(cfg.vision_services->geojson);
  ASSERT_TRUE(in) << cfg.vision_services->geojson;
  const json g = json::parse(in);
  EXPECT_EQ(g["type"], "FeatureCollection");
  int bodies = 0;
  for (const auto& ft : g["features"]) {
    EXPECT_EQ(ft["geometry"]["type"], "Point");
    if (!ft["properties"]["is_body"].get<bool>()) continue;
    ++bodies;
    const auto at = en_of(f, ft["geometry"]["coordinates"][1], ft["geometry"]["coordinates"][0]);
    for (const auto& other : truth.not_bodies) EXPECT_GT(dist(at, other), 5);
  }
  EXPECT_EQ(bodies, 3);
  const auto stopped = lines.find([](const json& j) { return j.value("node", "") == "vision" && j.value("event", "") == "stopped"; });
  ASSERT_TRUE(stopped);
  EXPECT_GT((*stopped)["frames"].get<int>(), 100);
}
