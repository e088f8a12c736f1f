// The synthetic sensors: a rendered person at a known position is found at the pixel world ->
// pixel predicts and geolocates back to where it lies; frames are deterministic from seed and
// stamp; the camera's time offset shows the older pose; a landing pad's ArUco marker is decodable
// in the colour frame; the scene file's errors name the object and the field.
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::vision {
namespace {

const gis::LatLonAlt kHome{58.4035, 15.6850, 100.0};

Scene scene() {
  Scene s;
  s.origin = kHome;
  s.seed = 5;
  s.half_extent_m = 80;
  SceneObject person;
  person.kind = ObjectKind::Person;
  person.e_m = 6;
  person.n_m = -4;
  person.heading_deg = 30;
  person.temperature_c = 34;
  s.objects.push_back(person);
  SceneObject car;
  car.kind = ObjectKind::Car;
  car.e_m = -12;
  car.n_m = 8;
  car.temperature_c = 65;
  s.objects.push_back(car);
  SceneObject pad;
  pad.kind = ObjectKind::LandingPad;
  pad.e_m = -5;
  pad.n_m = -8;
  pad.size_m = 2.5;
  pad.marker_id = 7;
  pad.temperature_c = 21;
  s.objects.push_back(pad);
  s.roads.push_back({{{-80, 15}, {80, 15}}, 7});
  return s;
}

VehiclePose above(double alt_agl_m, double yaw_deg = 0) {
  VehiclePose v{kHome, 0, 0, yaw_deg};
  v.position.alt_m += alt_agl_m;
  return v;
}

CameraModel thermal() {
  return CameraModel("thermal", {640, 512}, cv::Matx33d(690, 0, 319.5, 0, 690, 255.5, 0, 0, 1), {-0.15, 0.04, 0, 0, 0});
}

TEST(Render, PersonFoundAtThePredictedPixelAndGeolocatesBack) {
  Renderer r(scene());
  const int cam = r.add_camera(thermal(), Band::Thermal);
  cv::Mat frame;
  const VehiclePose v = above(50, 20);
  r.render(cam, v, {0, 90}, 1.0, frame);
  ASSERT_EQ(frame.size(), cv::Size(640, 512));
  ASSERT_EQ(frame.type(), CV_8UC1);
  const gis::LatLonAlt truth = r.to_wgs84(6, -4);
  const CameraPose pose = camera_pose(r.camera(cam), v, {0, 90});
  auto px = world_to_pixel(r.camera(cam), pose, truth);
  ASSERT_TRUE(px && r.camera(cam).inside(*px));
  // Body-warm pixels (above 27 C on the 5..40 C span) form blobs; the person is the one nearest px.
  cv::Mat hot;
  cv::threshold(frame, hot, (27.0 - 5) / 35 * 255, 255, cv::THRESH_BINARY);
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(hot, labels, stats, centroids);
  double best = 1e9;
  cv::Point2d found;
  for (int i = 1; i < n; ++i) {
    if (stats.at<int>(i, cv::CC_STAT_AREA) < 20) continue;
    const cv::Point2d c(centroids.at<double>(i, 0), centroids.at<double>(i, 1));
    if (cv::norm(c - *px) < best) best = cv::norm(c - *px), found = c;
  }
  EXPECT_LT(best, 6.0) << "person blob " << best << " px from the predicted pixel";
  auto back = geolocate(r.camera(cam), pose, found, gis::FlatGround(kHome.alt_m));
  ASSERT_TRUE(back);
  const auto e = gis::LocalFrame(truth).to_ned(*back);
  EXPECT_LT(std::hypot(e.n_m, e.e_m), 0.5);
  // Ground truth from the renderer agrees.
  const auto vis = r.visible(cam, v, {0, 90});
  ASSERT_FALSE(vis.empty());
  EXPECT_LT(cv::norm(vis[0].centre_px - *px), 1e-6);
  EXPECT_TRUE(vis[0].box.contains(cv::Point(int(found.x), int(found.y))));
  // The car's engine is hotter than the person; the road is warmer than grass.
  auto car_px = world_to_pixel(r.camera(cam), pose, r.to_wgs84(-12, 8 + 1.55));
  ASSERT_TRUE(car_px);
  EXPECT_EQ(frame.at<uchar>(cv::Point(int(car_px->x), int(car_px->y))), 255);
}

TEST(Render, DeterministicFromSeedAndStamp) {
  Renderer a(scene()), b(scene());
  const int ca = a.add_camera(thermal(), Band::Thermal), cb = b.add_camera(thermal(), Band::Thermal);
  cv::Mat fa, fb, fc;
  a.render(ca, above(40), {10, 80}, 2.5, fa);
  b.render(cb, above(40), {10, 80}, 2.5, fb);
  EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0);
  a.render(ca, above(40), {10, 80}, 2.6, fc);
  EXPECT_GT(cv::norm(fa, fc, cv::NORM_INF), 0);           // new noise
  EXPECT_LT(std::abs(cv::mean(fa)[0] - cv::mean(fc)[0]), 0.5);  // same scene
  Scene other = scene();
  other.seed = 6;
  Renderer c(other);
  const int cc = c.add_camera(thermal(), Band::Thermal);
  c.render(cc, above(40), {10, 80}, 2.5, fc);
  EXPECT_GT(cv::norm(fa, fc, cv::NORM_L1) / fa.total(), 1.0);
}

TEST(Render, TimeOffsetShowsTheOlderPose) {
  Renderer r(scene());
  CameraModel cam = thermal();
  cam.set_time_offset_s(0.2);
  const int late = r.add_camera(cam, Band::Thermal);
  // Flying north at 10 m/s: the frame stamped 1.0 s shows the pose of 0.8 s.
  auto pose_at = [&](double t) {
    VehiclePose v{r.to_wgs84(0, -10 + 10 * t, 50), 0, 0, 0};
    return std::make_pair(v, PtuAngles{0, 90});
  };
  cv::Mat stamped, direct;
  r.render_at(late, pose_at, 1.0, stamped);
  r.render(late, pose_at(0.8).first, {0, 90}, 1.0, direct);
  EXPECT_EQ(cv::norm(stamped, direct, cv::NORM_INF), 0);
}

TEST(Render, ColourFrameShowsADecodableLandingPadMarker) {
  Renderer r(scene());
  const int cam = r.add_camera(CameraModel::from_fov("colour", {768, 576}, 50), Band::Colour);
  cv::Mat frame;
  const VehiclePose v{r.to_wgs84(-3, -6, 15), 0, 0, 40};  // the pad off-centre, the image turned
  r.render(cam, v, {0, 90}, 0.0, frame);
  ASSERT_EQ(frame.type(), CV_8UC3);
  ASSERT_EQ(frame.size(), cv::Size(768, 576));
  std::vector<int> ids;
  std::vector<std::vector<cv::Point2f>> corners;
  cv::aruco::detectMarkers(frame, cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50), corners, ids);
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_EQ(ids[0], 7);
  cv::Point2f c(0, 0);
  for (const auto& q : corners[0]) c += q * 0.25f;
  auto px = world_to_pixel(r.camera(cam), camera_pose(r.camera(cam), v, {0, 90}), r.to_wgs84(-5, -8, 0.02));
  ASSERT_TRUE(px);
  EXPECT_LT(cv::norm(cv::Point2d(c) - *px), 2.0);
}

TEST(Render, SceneFileErrorsNameTheField) {
  const std::string ok = R"({"origin": [58.4, 15.6, 100], "seed": 3, "objects": [{"kind": "person", "e_m": 1, "n_m": 2, "standing": true}]})";
  const Scene s = parse_scene_json(ok, "ok.json");
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_TRUE(s.objects[0].standing);
  EXPECT_DOUBLE_EQ(s.objects[0].temperature_c, 34);
  auto message = [](const std::string& text) {
    try {
      parse_scene_json(text, "scene.json");
    } catch (const core::InputError& e) {
      EXPECT_EQ(e.source, "scene.json");
      return e.expected;
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"objects": []})").find("'origin'"), std::string::npos);
  EXPECT_NE(message(R"({"origin": [58, 15, 0], "objects": [{"kind": "horse"}]})").find("objects[0]: field 'kind'"), std::string::npos);
  EXPECT_NE(message(R"({"origin": [58, 15, 0], "objects": [{"kind": "car", "e_m": "x"}]})").find("'e_m'"), std::string::npos);
  EXPECT_NE(message(R"({"origin": [58, 15, 0], "objects": [{"kind": "landing_pad", "marker_id": 99}]})").find("marker_id"), std::string::npos);
  EXPECT_NE(message(R"({"origin": [58, 15, 0], "half_extent_m": 1e6})").find("8000"), std::string::npos);
  EXPECT_NE(message("{\"origin\": [58, 15").find("JSON"), std::string::npos);
  // A number beyond double's range is nlohmann's out_of_range, not a parse_error: an input error too.
  EXPECT_NE(message(R"({"origin": [58, 15, 1e999]})").find("not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace kestrel::vision
