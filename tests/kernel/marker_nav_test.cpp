// Marker navigation (kernel/estimation/marker_nav.hpp): the floor map's geometry, the body's pose from
// the markers in view (exact, with noise against its own covariance, the IPPE candidate chosen by the
// prediction), and the rendered-image path of the simulator (sim/marker_camera.hpp): renderer ->
// marker detector -> pose, against the true pose.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "kestrel/kernel/estimation/marker_navigator.hpp"
#include "kestrel/kernel/sim/marker_camera.hpp"
#include "kestrel/kernel/sim/rng.hpp"

#include <opencv2/calib3d.hpp>

using namespace kestrel;
using namespace kestrel::kernel;

namespace {

MarkerMapById grid_map(double spacing_m, int n, double size_m) {
  MarkerMapById map;
  int id = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j, ++id)
      map[id] = floor_marker(id, size_m, (i - (n - 1) / 2.0) * spacing_m, (j - (n - 1) / 2.0) * spacing_m, 0.3 * id, 0.02);
  return map;
}

vision::CameraModel down_camera() { return vision::CameraModel::from_fov("down", {640, 480}, 70); }

sim::RigidBodyState body_at(Eigen::Vector3d p, double roll, double pitch, double yaw) {
  sim::RigidBodyState s;
  s.pos_ned_m = p;
  s.att = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  s.on_ground = false;
  return s;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}

}  // namespace

TEST(MarkerNav, FloorMarkerCornersFollowOpenCvOrderAndHeading) {
  const MapMarker m = floor_marker(3, 0.2, 1.0, 2.0, 0.0, 0.0);
  const auto c = m.corners_world();
  // Heading 0: top edge towards +x (north), image right towards +y (east); corner 0 is top-left.
  EXPECT_NEAR((c[0] - Eigen::Vector3d(1.1, 1.9, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((c[1] - Eigen::Vector3d(1.1, 2.1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((c[2] - Eigen::Vector3d(0.9, 2.1, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(m.rot.determinant(), 1.0, 1e-12);
  const MapMarker turned = floor_marker(4, 0.2, 0, 0, std::numbers::pi / 2);
  EXPECT_NEAR((turned.corners_world()[0] - Eigen::Vector3d(0.1, 0.1, 0)).norm(), 0, 1e-12);
}

TEST(MarkerNav, ExactCornersGiveTheExactPose) {
  const auto map = grid_map(1.0, 5, 0.25);
  const auto cam = down_camera();
  const CameraMount mount = camera_mount(cam, vision::PtuAngles{0, 90});
  const auto s = body_at({0.3, -0.2, -1.8}, 0.05, -0.04, 0.7);
  const auto seen = sim::projected_markers(map, cam, mount, s);
  ASSERT_GE(seen.size(), 3u);
  const auto fix = locate_body(seen, cam, mount, 1.0, nullptr);
  ASSERT_TRUE(fix);
  EXPECT_LT((fix->pos_m - s.pos_ned_m).norm(), 1e-6);
  EXPECT_LT(angle_between(fix->att, s.att), 1e-6);
  EXPECT_EQ(fix->markers, static_cast<int>(seen.size()));
}

TEST(MarkerNav, NoisyCornersScatterAsTheirCovarianceSays) {
  const auto map = grid_map(1.0, 5, 0.25);
  const auto cam = down_camera();
  const CameraMount mount = camera_mount(cam, vision::PtuAngles{0, 90});
  const auto s = body_at({0.1, 0.4, -1.5}, -0.03, 0.06, -1.2);
  sim::Rng rng(11);
  double d2 = 0;
  const int trials = 300;
  for (int k = 0; k < trials; ++k) {
    auto seen = sim::projected_markers(map, cam, mount, s);
    for (auto& m : seen)
      for (auto& c : m.corners_px) c += Eigen::Vector2d(rng.normal(0.5), rng.normal(0.5));
    const auto fix = locate_body(seen, cam, mount, 0, nullptr, LocateParams{0.5, 3});
    ASSERT_TRUE(fix);
    Eigen::Matrix<double, 6, 1> e;
    const Eigen::AngleAxisd da(s.att.conjugate() * fix->att);
    e << fix->pos_m - s.pos_ned_m, da.axis() * da.angle();
    d2 += e.dot(fix->cov.ldlt().solve(e));
  }
  EXPECT_NEAR(d2 / trials, 6.0, 1.0);  // chi-square with 6 degrees of freedom
}

TEST(MarkerNav, SingleObliqueMarkerWithAPredictionGivesTheRightAttitude) {
  MarkerMapById map;
  map[7] = floor_marker(7, 0.3, 0, 0, 0);
  const auto cam = down_camera();
  const CameraMount mount = camera_mount(cam, vision::PtuAngles{0, 90});
  // Seen obliquely (about 45 degrees) the two IPPE solutions are far apart; started from the one
  // nearer a (slightly wrong) prediction, the pose comes out right every time.
  const auto s = body_at({-1.5, 0.1, -1.5}, 0.02, 0.5, 0.0);
  sim::Rng rng(12);
  NavEstimate pred;
  pred.att = s.att * Eigen::Quaterniond(Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitY()));  // a slightly wrong prediction
  int right = 0;
  for (int k = 0; k < 50; ++k) {
    auto seen = sim::projected_markers(map, cam, mount, s);
    ASSERT_EQ(seen.size(), 1u);
    for (auto& c : seen[0].corners_px) c += Eigen::Vector2d(rng.normal(0.5), rng.normal(0.5));
    const auto fix = locate_body(seen, cam, mount, 0, &pred);
    if (fix && angle_between(fix->att, s.att) < 0.05) ++right;
  }
  EXPECT_EQ(right, 50);
}

TEST(MarkerNav, AVisionMarkerMapPlacedInTheWorldGivesTheSameMarkers) {
  // The floor map expressed in the frame of its marker 0 (as vision::MarkerMap builds it), saved as
  // JSON, reloaded and placed back in the world by marker 0's world pose.
  const auto floor = grid_map(1.0, 3, 0.25);
  const MapMarker& origin = floor.at(0);
  vision::MarkerMap vm("DICT_4X4_50", 0.25);
  for (const auto& [id, m] : floor) {
    const Eigen::Matrix3d r = origin.rot.transpose() * m.rot;
    const Eigen::Vector3d t = origin.rot.transpose() * (m.pos_m - origin.pos_m);
    cv::Matx33d rc;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) rc(i, j) = r(i, j);
    vision::MapMarker v;
    v.id = id, v.size_m = m.size_m;
    cv::Rodrigues(rc, v.rvec);
    v.tvec = {t.x(), t.y(), t.z()};
    vm.set_marker(v);
  }
  const auto back = world_markers(vision::MarkerMap::parse_json(vm.to_json(), "map.json"), origin.rot, origin.pos_m);
  ASSERT_EQ(back.size(), floor.size());
  for (const auto& [id, m] : floor) {
    EXPECT_LT((back.at(id).pos_m - m.pos_m).norm(), 1e-6) << id;
    EXPECT_LT((back.at(id).rot - m.rot).norm(), 1e-6) << id;
  }
}

TEST(MarkerNav, NothingMappedInViewGivesNoFix) {
  const auto cam = down_camera();
  const CameraMount mount = camera_mount(cam, vision::PtuAngles{0, 90});
  EXPECT_FALSE(locate_body({}, cam, mount, 0, nullptr));
}

TEST(MarkerNav, RenderedFrameThroughTheDetectorGivesThePoseWithinACentimetre) {
  const auto map = grid_map(1.0, 5, 0.25);
  const auto cam = down_camera();
  sim::VehicleParams vp = sim::quadrotor_params();
  sim::RigidBody body(vp);
  int good = 0, frames = 0;
  const gis::LatLonAlt home{58.39, 15.57, 100};
  sim::RenderedMarkerPoses src(body, map, home, cam, vision::PtuAngles{0, 90}, 20, 5);
  const std::vector<sim::RigidBodyState> poses{body_at({0.2, 0.1, -1.6}, 0.04, -0.02, 0.3),
                                               body_at({-0.6, 0.5, -2.0}, -0.05, 0.05, -2.0),
                                               body_at({0.9, -0.8, -1.2}, 0.0, 0.08, 1.4)};
  for (size_t k = 0; k < poses.size(); ++k) {
    body.reset(poses[k]);
    std::vector<PoseFix> fixes;
    src.poll(static_cast<double>(k), nullptr, fixes);
    ++frames;
    ASSERT_EQ(fixes.size(), 1u) << "pose " << k;
    const double dp = (fixes[0].pos_m - poses[k].pos_ned_m).norm();
    const double da = angle_between(fixes[0].att, poses[k].att) * 180 / std::numbers::pi;
    EXPECT_LT(dp, 0.01) << "pose " << k;
    EXPECT_LT(da, 0.5) << "pose " << k;
    if (dp < 0.01) ++good;
  }
  EXPECT_EQ(src.frames(), frames);
  EXPECT_EQ(good, frames);
  EXPECT_EQ(src.last_frame().type(), CV_8UC1);
}
