// The saliency map (Algorithm 1, eq. 2.18): certainty from T_body / T_frame with T_frame from the
// footprint, the threshold and minimum observation time, confirmation events, GeoJSON output, the
// merge of two UAVs' maps, and a seeded scan over true bodies and false detections.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "kestrel/vision/geolocation.hpp"
#include "kestrel/vision/saliency.hpp"

namespace kestrel::vision {
namespace {

const gis::LatLonAlt kHome{58.4035, 15.6850, 100.0};

gis::LatLonAlt at(double e, double n) {
  auto p = gis::LocalFrame(kHome).to_geodetic(gis::Enu{e, n, 0});
  p.alt_m = kHome.alt_m;
  return p;
}

std::vector<gis::LatLonAlt> square(double e, double n, double half) {
  return {at(e - half, n - half), at(e + half, n - half), at(e + half, n + half), at(e - half, n + half)};
}

SaliencyConfig config() {
  SaliencyConfig c;
  c.origin = kHome;
  c.merge_radius_m = 3;
  c.threshold = 0.5;
  c.min_observation_s = 1.0;
  return c;
}

TEST(Saliency, CertaintyIsBodyTimeOverFrameTime) {
  SaliencyMap map(config());
  for (int i = 0; i < 8; ++i) {
    SaliencyFrame f{i * 0.2, 0.2, square(0, 0, 20), {}};
    if (i % 4 != 3) f.observations.push_back({at(0.3 * (i % 2), 0.1), "person", 0.9});
    map.update(f);
  }
  ASSERT_EQ(map.bodies().size(), 1u);
  const Body& b = map.bodies()[0];
  EXPECT_NEAR(b.t_frame_s, 1.6, 1e-9);  // in view every frame, detected or not
  EXPECT_NEAR(b.t_body_s, 1.2, 1e-9);
  EXPECT_NEAR(b.certainty(), 0.75, 1e-9);
  EXPECT_TRUE(b.confirmed);
  EXPECT_EQ(b.observations, 6);
  const auto p = gis::LocalFrame(kHome).to_enu(b.position);
  EXPECT_NEAR(p.e_m, 0.1, 1e-6);  // the average of the observations (0, 0.3, 0, 0, 0.3, 0)
  EXPECT_NEAR(p.n_m, 0.1, 1e-6);
}

TEST(Saliency, MinimumObservationTimeAndThreshold) {
  SaliencyMap map(config());
  std::vector<SaliencyEvent> seen;
  map.on_event([&](const SaliencyEvent& e) { seen.push_back(e); });
  // Detected in each of the first 4 frames: p = 1 but T_frame = 0.8 s < 1 s: not yet a body.
  for (int i = 0; i < 4; ++i) map.update({i * 0.2, 0.2, square(0, 0, 20), {{at(0, 0), "person", 0.8}}});
  EXPECT_FALSE(map.bodies()[0].confirmed);
  EXPECT_TRUE(map.take_events().empty());
  map.update({0.8, 0.2, square(0, 0, 20), {{at(0, 0), "person", 0.8}}});
  auto events = map.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, SaliencyEvent::Kind::Confirmed);
  EXPECT_DOUBLE_EQ(events[0].t_s, 0.8);
  const auto j = nlohmann::json::parse(events[0].json());
  EXPECT_EQ(j["event"], "body_confirmed");
  EXPECT_EQ(j["class"], "person");
  // Then in view and never detected again: the certainty falls below 0.5 and the body is withdrawn.
  for (int i = 5; i < 11; ++i) map.update({i * 0.2, 0.2, square(0, 0, 20), {}});
  events = map.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].kind, SaliencyEvent::Kind::Withdrawn);
  EXPECT_EQ(seen.size(), 2u);  // the callback saw both
  // Out of view, T_frame stops growing.
  const double t_frame = map.bodies()[0].t_frame_s;
  map.update({3.0, 0.2, square(100, 100, 20), {}});
  EXPECT_DOUBLE_EQ(map.bodies()[0].t_frame_s, t_frame);
}

TEST(Saliency, EarlierFramesWithThePlaceInViewCount) {
  // In view from t = 0, first detected at t = 0.8: T_frame counts the four frames before too (the
  // footprint history), so a place the detector took long to see is less certain.
  SaliencyConfig with = config(), without = config();
  without.history_s = 0;
  SaliencyMap a(with), b(without);
  for (int i = 0; i < 8; ++i) {
    SaliencyFrame f{i * 0.2, 0.2, square(0, 0, 20), {}};
    if (i >= 4) f.observations.push_back({at(1, 1), "person", 0.9});
    a.update(f);
    b.update(f);
  }
  EXPECT_NEAR(a.bodies()[0].t_frame_s, 1.6, 1e-9);
  EXPECT_NEAR(a.bodies()[0].certainty(), 0.5, 1e-9);
  EXPECT_NEAR(b.bodies()[0].t_frame_s, 0.8, 1e-9);
  // A frame elsewhere does not count.
  SaliencyMap c(with);
  c.update({0, 0.2, square(100, 0, 20), {}});
  c.update({0.2, 0.2, square(0, 0, 20), {{at(0, 0), "person", 1}}});
  EXPECT_NEAR(c.bodies()[0].t_frame_s, 0.2, 1e-9);
}

TEST(Saliency, MergeRadiusAndClassesSeparateBodies) {
  SaliencyMap map(config());
  map.update({0, 0.2, square(0, 0, 30), {{at(0, 0), "person", 1}, {at(2.5, 0), "person", 1}, {at(10, 0), "person", 1},
                                         {at(0, 0.5), "car", 1}}});
  EXPECT_EQ(map.bodies().size(), 3u);  // 2.5 m apart merges; 10 m does not; a car is not a person
}

TEST(Saliency, MergesTwoUavsMaps) {
  SaliencyMap a(config()), b(config());
  for (int i = 0; i < 5; ++i) a.update({i * 0.2, 0.2, square(0, 0, 20), {{at(0, 0), "person", 1}}});
  for (int i = 0; i < 5; ++i) b.update({i * 0.2, 0.2, square(0, 0, 20), {{at(1, 0), "person", 1}}});
  b.update({1.0, 0.2, square(50, 0, 20), {{at(50, 0), "person", 1}}});
  a.take_events();
  a.merge(b, 2.0);
  ASSERT_EQ(a.bodies().size(), 2u);
  EXPECT_NEAR(a.bodies()[0].t_frame_s, 2.0, 1e-9);
  EXPECT_EQ(a.bodies()[0].observations, 10);
  EXPECT_NEAR(gis::LocalFrame(kHome).to_enu(a.bodies()[0].position).e_m, 0.5, 1e-6);
  EXPECT_TRUE(a.bodies()[0].confirmed);
  EXPECT_FALSE(a.bodies()[1].confirmed);  // seen 0.2 s only
}

TEST(Saliency, GeoJsonWrittenAtomically) {
  SaliencyMap map(config());
  for (int i = 0; i < 6; ++i) map.update({i * 0.2, 0.2, square(0, 0, 20), {{at(3, 4), "person", 0.7}}});
  const auto dir = std::filesystem::path(KESTREL_BINARY_DIR) / "tests" / "vision" / "tmp";
  std::filesystem::create_directories(dir);
  const auto path = (dir / "bodies.geojson").string();
  map.write_geojson(path);
  std::ifstream in(path);
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["type"], "FeatureCollection");
  ASSERT_EQ(j["features"].size(), 1u);
  const auto& f = j["features"][0];
  EXPECT_EQ(f["geometry"]["type"], "Point");
  EXPECT_NEAR(f["geometry"]["coordinates"][1].get<double>(), at(3, 4).lat_deg, 1e-9);
  EXPECT_EQ(f["properties"]["is_body"], true);
  EXPECT_DOUBLE_EQ(f["properties"]["certainty"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(f["properties"]["first_seen_t"].get<double>(), 0.0);
  EXPECT_NEAR(f["properties"]["mean_score"].get<double>(), 0.7, 1e-12);
}

TEST(Saliency, ScanConfirmsTheBodiesAndNotTheFalseDetections) {
  // A nadir thermal camera at 50 m flies north over 6 bodies at 5 m/s, 10 frames/s; the detector
  // finds a body in view with probability 0.7 (1.5 px noise) and fires twice a second somewhere
  // at random in the frame. The false detections scatter, so none is seen often enough.
  const CameraModel cam = CameraModel::from_fov("thermal", {640, 512}, 50);
  const gis::FlatGround ground(kHome.alt_m);
  const std::vector<std::pair<double, double>> truth{{-8, 20}, {0, 40}, {6, 60}, {-3, 80}, {9, 100}, {2, 120}};
  std::mt19937 rng(14);
  std::uniform_real_distribution<double> u01(0, 1), col(0, 639), row(0, 511);
  std::normal_distribution<double> px_noise(0, 1.5);
  SaliencyMap map(config());
  for (int i = 0; i <= 300; ++i) {
    const double t = i * 0.1;
    VehiclePose v{at(0, -20 + 5 * t), 0, 0, 0};
    v.position.alt_m = kHome.alt_m + 50;
    const CameraPose pose = camera_pose(cam, v, {0, 90});
    std::vector<PixelDetection> dets;
    for (const auto& [e, n] : truth) {
      auto px = world_to_pixel(cam, pose, at(e, n));
      if (!px || !cam.inside(*px) || u01(rng) > 0.7) continue;
      const double x = px->x + px_noise(rng), y = px->y + px_noise(rng);
      dets.push_back({"person", x, y, 0.8});
    }
    if (u01(rng) < 0.2) {
      const double x = col(rng), y = row(rng);
      dets.push_back({"person", x, y, 0.6});
    }
    map.update(make_saliency_frame(cam, pose, ground, dets, t, 0.1));
  }
  int confirmed = 0;
  for (const auto& b : map.bodies()) {
    if (!b.confirmed) continue;
    ++confirmed;
    const auto p = gis::LocalFrame(kHome).to_enu(b.position);
    double best = 1e9;
    for (const auto& [e, n] : truth) best = std::min(best, std::hypot(p.e_m - e, p.n_m - n));
    EXPECT_LT(best, 0.3) << "a confirmed body is not a true one";
  }
  EXPECT_EQ(confirmed, 6);
  EXPECT_GT(map.bodies().size(), 6u);  // the false detections are in the map, unconfirmed
}

}  // namespace
}  // namespace kestrel::vision
