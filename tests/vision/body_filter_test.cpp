// The thesis-style body detector (body_filter.hpp) on rendered radiometric frames with a road through
// the view: roads at several angles and widths, warmer than the ground (sun-warm) or cooler, people
// lying and standing on the road and beside it, a dummy, a car with a warm engine and a body-hot
// warm patch. Every person is found once, where it is; nothing is found on the road's edges, the
// patch or the car.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/vision/body_filter.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/saliency.hpp"

namespace kestrel::vision {
namespace {

const gis::LatLonAlt kHome{58.4035, 15.6850, 100.0};
constexpr double kMinC = 5, kMaxC = 40;  // the sensor's 8-bit span (SensorEffects defaults)
constexpr double kDeg = std::numbers::pi / 180;

struct RoadCase {
  double heading_deg;  // the road's direction, clockwise from north
  double width_m;
  double road_c;       // the ground is 15 C
};

std::string name(const RoadCase& c) {
  std::ostringstream s;
  s << "road " << c.heading_deg << " deg, " << c.width_m << " m wide, " << c.road_c << " C";
  return s.str();
}

void PrintTo(const RoadCase& c, std::ostream* os) { *os << name(c); }

/// A point `s` metres along the road (through the origin) and `d` metres to its right.
cv::Point2d along(const RoadCase& c, double s, double d) {
  const double h = c.heading_deg * kDeg;
  return {s * std::sin(h) + d * std::cos(h), s * std::cos(h) - d * std::sin(h)};
}

SceneObject object(ObjectKind kind, cv::Point2d en, double heading_deg, bool standing = false,
                   double temperature_c = 34) {
  SceneObject o;
  o.kind = kind;
  o.e_m = en.x, o.n_m = en.y;
  o.heading_deg = heading_deg;
  o.standing = standing;
  o.temperature_c = temperature_c;
  return o;
}

constexpr double kSecond = 30;  // metres along the road: the second frame's centre

/// Two frames' worth of scene along the road: at s = 0 people on and beside it; at s = kSecond a
/// car on it, a warm patch and a dummy beside it, and a person standing on its edge.
Scene road_scene(const RoadCase& c, std::uint64_t seed) {
  Scene s;
  s.origin = kHome;
  s.seed = seed;
  s.half_extent_m = 60;
  s.ground_res_m = 0.05;
  s.ground_temperature_c = 15;
  s.road_temperature_c = c.road_c;
  s.roads.push_back({{along(c, -58, 0), along(c, 58, 0)}, c.width_m});
  const double edge = c.width_m / 2, h = c.heading_deg;
  using K = ObjectKind;
  s.objects.push_back(object(K::Person, along(c, -4, 0), h + 30));                    // lying on the road
  s.objects.push_back(object(K::Person, along(c, 0, edge / 2), h, true));             // standing on it
  s.objects.push_back(object(K::Person, along(c, 4, -(edge + 0.7)), h));              // lying beside, along it
  s.objects.push_back(object(K::Person, along(c, -1.5, edge + 1.0), h + 90, true));   // standing beside
  s.objects.push_back(object(K::Person, along(c, 2.5, edge + 1.4), h + 75));          // lying beside, across it
  s.objects.push_back(object(K::Car, along(c, kSecond + 4, -edge / 2), h, false, 70));
  SceneObject patch = object(K::WarmPatch, along(c, kSecond - 4, -(edge + 2.2)), 0, false, 34);
  patch.size_m = 2.0;
  s.objects.push_back(patch);
  s.objects.push_back(object(K::Dummy, along(c, kSecond + 1, edge + 1.5), h + 40, false, 24));
  s.objects.push_back(object(K::Person, along(c, kSecond - 1.5, edge - 0.4), h, true));  // on the edge
  return s;
}

struct Frame {
  cv::Mat celsius;
  std::vector<VisibleObject> truth;
  double gsd_m;
};

Frame render(const Renderer& r, int cam, cv::Point2d centre_en, double height_m, double yaw_deg, double t_s) {
  VehiclePose v{r.to_wgs84(centre_en.x, centre_en.y, height_m), 0, 0, yaw_deg};
  const PtuAngles nadir{0, 90};
  cv::Mat grey;
  r.render(cam, v, nadir, t_s, grey);
  Frame f;
  grey.convertTo(f.celsius, CV_32F, (kMaxC - kMinC) / 255.0, kMinC);
  f.truth = r.visible(cam, v, nadir);
  const auto& m = r.camera(cam);
  f.gsd_m = 2 * height_m * std::tan(m.hfov_deg() * kDeg / 2) / m.image_size().width;
  return f;
}

/// Every person and dummy in `f` seen whole (its box `margin_px` inside the image, where the
/// detector takes detections) found exactly once within `tol_m`; nothing else found. Returns how
/// many had to be found.
int expect_people_only(const Scene& scene, const Frame& f, const std::vector<PixelDetection>& dets,
                       const std::string& what, double tol_m = 0.6, int margin_px = BodyFilter{}.edge_px + 2) {
  std::vector<int> hits(f.truth.size(), 0);
  for (const auto& d : dets) {
    bool body = false;
    for (size_t i = 0; i < f.truth.size(); ++i) {
      const auto kind = scene.objects[f.truth[i].index].kind;
      if (kind != ObjectKind::Person && kind != ObjectKind::Dummy) continue;
      const double dist_m = std::hypot(d.u_px - f.truth[i].centre_px.x, d.v_px - f.truth[i].centre_px.y) * f.gsd_m;
      if (dist_m <= tol_m) {
        ++hits[i];
        body = true;
      }
    }
    if (!body) {
      std::string near = "nothing";
      double best = 1e9;
      for (const auto& t : f.truth) {
        const double dist_m = std::hypot(d.u_px - t.centre_px.x, d.v_px - t.centre_px.y) * f.gsd_m;
        if (dist_m < best) best = dist_m, near = to_string(scene.objects[t.index].kind);
      }
      ADD_FAILURE() << what << ": false body at pixel (" << d.u_px << ", " << d.v_px << "), score " << d.score
                    << "; nearest object: " << near << " at " << best << " m";
    }
  }
  int required = 0;
  for (size_t i = 0; i < f.truth.size(); ++i) {
    const auto& o = scene.objects[f.truth[i].index];
    if (o.kind != ObjectKind::Person && o.kind != ObjectKind::Dummy) continue;
    const cv::Rect& b = f.truth[i].box;
    if (b.x < margin_px || b.y < margin_px || b.x + b.width > f.celsius.cols - margin_px ||
        b.y + b.height > f.celsius.rows - margin_px)
      continue;  // cut by the image's edge: the detector rightly leaves it (and may find it)
    ++required;
    EXPECT_EQ(hits[i], 1) << what << ": " << to_string(o.kind) << (o.standing ? " standing" : " lying") << " at ("
                          << o.e_m << ", " << o.n_m << ") m, pixel (" << f.truth[i].centre_px.x << ", "
                          << f.truth[i].centre_px.y << ") found " << hits[i] << " times";
  }
  return required;
}

class RoadBodies : public ::testing::TestWithParam<RoadCase> {};

TEST_P(RoadBodies, PeopleOnAndBesideTheRoadFoundAndNothingOnItsEdges) {
  const RoadCase c = GetParam();
  const std::uint64_t seed = 11 + static_cast<std::uint64_t>(c.heading_deg * 7 + c.width_m * 13 + c.road_c);
  const Scene scene = road_scene(c, seed);
  Renderer r(scene);
  const int cam = r.add_camera(CameraModel::from_fov("thermal", {640, 512}, 50), Band::Thermal);
  const BodyFilter filter;
  int required = 0;
  for (const double s : {0.0, kSecond}) {
    for (const double height : {25.0, 40.0}) {
      const Frame f = render(r, cam, along(c, s, 0), height, 10, s + height);
      const auto dets = detect_bodies(f.celsius, height, 50, filter);
      required += expect_people_only(scene, f, dets, name(c) + ", frame at " + std::to_string(int(s)) + " m along, " +
                                             std::to_string(int(height)) + " m high");
    }
  }
  EXPECT_GE(required, 12);  // six people and the dummy, at two heights: most seen whole
}

// Sun-warm roads (10 C warmer than the ground, near the renderer's default of 9 C) and cool ones (7 C
// cooler), 2 to 14 m wide, at angles all round.
INSTANTIATE_TEST_SUITE_P(Roads, RoadBodies,
                         ::testing::Values(RoadCase{0, 7, 25}, RoadCase{30, 3, 25}, RoadCase{75, 12, 25},
                                           RoadCase{120, 5, 25}, RoadCase{15, 2, 25}, RoadCase{135, 14, 25},
                                           RoadCase{90, 7, 8}, RoadCase{160, 12, 8}, RoadCase{60, 10, 8},
                                           RoadCase{105, 3, 8}),
                         [](const ::testing::TestParamInfo<RoadCase>& i) {
                           return "at" + std::to_string(int(i.param.heading_deg)) + "deg_" +
                                  std::to_string(int(i.param.width_m)) + "m_" +
                                  std::to_string(int(i.param.road_c)) + "C";
                         });

// The search-and-rescue camera (320 x 256, 50 degrees) at its scan height over a sun-warm road.
TEST(RoadBodiesCoarse, SmallFrameAtScanHeight) {
  const RoadCase c{60, 7, 25};
  const Scene scene = road_scene(c, 77);
  Renderer r(scene);
  const int cam = r.add_camera(CameraModel::from_fov("thermal", {320, 256}, 50), Band::Thermal);
  for (const double s : {0.0, kSecond}) {
    const Frame f = render(r, cam, along(c, s, 0), 30, -20, 1 + s);
    expect_people_only(scene, f, detect_bodies(f.celsius, 30, 50, BodyFilter{}), name(c) + " at 320x256, 30 m", 0.8);
  }
}

// The kernel vision node's example scene (examples/kernel/vision_scene.json: a road 10 C warmer than
// the ground along the flight, a person lying on it and one standing on its edge, a dummy beside it,
// a body-hot warm patch and a car on it) flown straight over, north at 25 m and 5 m/s with the
// example's 640 x 512 camera at 5 frames/s, the detections into the saliency map as the node does
// (the example's merge radius 3 m, threshold 0.5, 1 s): each person and the dummy confirmed once
// within 1 m, nothing else confirmed.
TEST(RoadBodiesFlown, TheKernelExampleSceneWithItsRoadConfirmsThePeopleOnly) {
  const Scene scene = read_scene_json(std::string(KESTREL_SOURCE_DIR) + "/examples/kernel/vision_scene.json");
  ASSERT_FALSE(scene.roads.empty());
  Renderer r(scene);
  const CameraModel model = CameraModel::from_fov("thermal", {640, 512}, 50);
  const int cam = r.add_camera(model, Band::Thermal);
  SaliencyConfig sc;
  sc.origin = scene.origin;
  sc.merge_radius_m = 3, sc.threshold = 0.5, sc.min_observation_s = 1;
  SaliencyMap map(sc);
  const gis::FlatGround ground(scene.origin.alt_m);
  const BodyFilter filter;
  const PtuAngles nadir{0, 90};
  const double height = 25;
  cv::Mat grey, celsius;
  for (int k = 0; k <= 150; ++k) {
    const double t = k * 0.2;
    const VehiclePose v{r.to_wgs84(0, -5 + k * 1.0, height), 0, 0, 0};
    r.render(cam, v, nadir, t, grey);
    grey.convertTo(celsius, CV_32F, (kMaxC - kMinC) / 255.0, kMinC);
    const auto dets = detect_bodies(celsius, height, model.hfov_deg(), filter);
    auto f = make_saliency_frame(model, camera_pose(model, v, nadir), ground, dets, t, 0.2);
    shrink_footprint(f, model, height, scene.origin.alt_m, filter);
    map.update(f);
  }
  int people = 0;
  for (const auto& o : scene.objects) {
    if (o.kind != ObjectKind::Person && o.kind != ObjectKind::Dummy) continue;
    ++people;
    int near = 0;
    for (const auto& b : map.bodies())
      near += b.confirmed && std::hypot(b.e_m - o.e_m, b.n_m - o.n_m) <= 1.0;
    EXPECT_EQ(near, 1) << to_string(o.kind) << " at (" << o.e_m << ", " << o.n_m << ")";
  }
  EXPECT_EQ(people, 3);
  int confirmed = 0;
  for (const auto& b : map.bodies()) {
    if (!b.confirmed) continue;
    ++confirmed;
    double best = 1e9;
    for (const auto& o : scene.objects)
      if (o.kind == ObjectKind::Person || o.kind == ObjectKind::Dummy)
        best = std::min(best, std::hypot(b.e_m - o.e_m, b.n_m - o.n_m));
    EXPECT_LE(best, 1.0) << "a body confirmed at (" << b.e_m << ", " << b.n_m << "), " << best << " m from any person";
  }
  EXPECT_EQ(confirmed, people);
}

}  // namespace
}  // namespace kestrel::vision
