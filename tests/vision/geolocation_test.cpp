// Geolocation in simulation: project known ground points into a camera at a known pose (truth), then
// geolocate the pixels back — flat ground in closed form, an elevation grid by ray tracing — and
// check the propagated 95 % error ellipse against a seeded Monte Carlo with thesis-like noise.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <cstdio>
#include <random>

#include "kestrel/vision/geolocation.hpp"

namespace kestrel::vision {
namespace {

const gis::LatLonAlt kHome{58.4035, 15.6850, 100.0};

CameraModel thermal_camera() {
  // ThermalEye-like: 640x512, mild barrel distortion, mounted 0.3 m below the PTU pivot.
  CameraModel cam("thermal", {640, 512}, cv::Matx33d(600, 0, 322.5, 0, 602, 254.0, 0, 0, 1),
                  {-0.21, 0.08, 0.001, -0.0007, -0.01});
  Mounting m;
  m.ptu_pivot_body_m = {0.2, 0.0, 0.5};
  m.camera_offset_ptu_m = {0.05, -0.08, 0.1};
  cam.set_mounting(m);
  return cam;
}

VehiclePose vehicle_at(double alt_agl_m, double roll, double pitch, double yaw) {
  VehiclePose v;
  v.position = kHome;
  v.position.alt_m += alt_agl_m;
  v.roll_deg = roll;
  v.pitch_deg = pitch;
  v.yaw_deg = yaw;
  return v;
}

double horizontal_error_m(const gis::LatLonAlt& a, const gis::LatLonAlt& b) {
  const auto n = gis::LocalFrame(a).to_ned(b);
  return std::hypot(n.n_m, n.e_m);
}

TEST(Camera, ProjectUndistortRoundTrip) {
  const CameraModel cam = thermal_camera();
  for (double u : {0.0, 100.0, 320.0, 639.0})
    for (double v : {0.0, 256.0, 511.0}) {
      const cv::Vec3d r = cam.ray({u, v});
      cv::Point2d back;
      ASSERT_TRUE(cam.project(r * 7.0, back));
      EXPECT_NEAR(back.x, u, 1e-6);
      EXPECT_NEAR(back.y, v, 1e-6);
    }
  cv::Point2d behind;
  EXPECT_FALSE(cam.project({0, 0, -1}, behind));
}

TEST(Camera, RayGridMatchesRays) {
  const CameraModel cam = thermal_camera();
  const RayGrid grid(cam);
  for (int v : {0, 200, 511})
    for (int u : {0, 333, 639}) {
      const auto r = cam.ray({double(u), double(v)});
      EXPECT_NEAR(grid.x[size_t(v) * 640 + u], r[0], 1e-6);
      EXPECT_NEAR(grid.y[size_t(v) * 640 + u], r[1], 1e-6);
    }
  cv::Mat frame(512, 640, CV_8U, cv::Scalar(100));
  EXPECT_EQ(grid.undistort_image(frame).size(), frame.size());
}

TEST(Geolocation, NadirCentrePixelIsBelowTheCamera) {
  const CameraModel cam = CameraModel::from_fov("c", {640, 480}, 50);
  const VehiclePose v = vehicle_at(50, 0, 0, 30);
  const CameraPose pose = camera_pose(cam, v, {0, 90});
  auto p = geolocate(cam, pose, {319.5, 239.5}, gis::FlatGround(kHome.alt_m));
  ASSERT_TRUE(p);
  EXPECT_LT(horizontal_error_m(*p, kHome), 1e-6);
  // The image top points to the nose (yaw 30): a pixel above the centre lies to the north-east.
  auto q = geolocate(cam, pose, {319.5, 100}, gis::FlatGround(kHome.alt_m));
  ASSERT_TRUE(q);
  const auto n = gis::LocalFrame(kHome).to_ned(*q);
  EXPECT_NEAR(std::atan2(n.e_m, n.n_m) * 180 / M_PI, 30, 1e-6);
  EXPECT_NEAR(std::hypot(n.n_m, n.e_m), 50 * (139.5 / (320 / std::tan(25 * M_PI / 180))), 1e-6);
}

TEST(Geolocation, FlatGroundWithinFiveCentimetresAtFiftyMetres) {
  const CameraModel cam = thermal_camera();
  const gis::FlatGround ground(kHome.alt_m);
  const gis::LocalFrame home(kHome);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-8, 8), off(-20, 20), yaw(-180, 180), pan(-30, 30), tilt(60, 90);
  double worst = 0;
  int seen = 0;
  for (int i = 0; i < 400; ++i) {
    // One draw per statement (a call's arguments are evaluated in an unspecified order).
    const double roll = ang(rng), pitch = ang(rng), heading = yaw(rng);
    const VehiclePose v = vehicle_at(50, roll, pitch, heading);
    const PtuAngles ptu{pan(rng), tilt(rng)};
    const CameraPose pose = camera_pose(cam, v, ptu);
    gis::LatLonAlt truth = home.to_geodetic(gis::Enu{off(rng), off(rng), 0});
    truth.alt_m = kHome.alt_m;
    auto px = world_to_pixel(cam, pose, truth);
    if (!px || !cam.inside(*px)) continue;
    ++seen;
    auto back = geolocate(cam, pose, *px, ground);
    ASSERT_TRUE(back);
    worst = std::max(worst, horizontal_error_m(*back, truth));
  }
  EXPECT_GT(seen, 100);
  std::printf("flat ground: worst error %.2e m over %d points\n", worst, seen);
  EXPECT_LE(worst, 0.05) << "worst flat-ground error " << worst << " m over " << seen << " points";
}

TEST(Geolocation, ElevationGridWithinTwentyCentimetres) {
  // A 200 m x 200 m hillside at 2 m cells, rising 0.25 m per metre eastwards plus a bump.
  const gis::LocalFrame home(kHome);
  const double cell_deg_lat = 2.0 / 111320.0, cell_deg_lon = 2.0 / (111320.0 * std::cos(kHome.lat_deg * M_PI / 180));
  const int n = 101;
  // ESRI ASCII grids have square cells in degrees: cellsize is in latitude degrees, so a cell is
  // 2 m north-south and 2 m x cos(lat) (1.05 m) east-west, and the grid's west edge is 50 of those
  // cells west of home (it covers +-52 m east-west, +-100 m north-south: the whole footprint).
  auto num = [](double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.12g", v);  // std::to_string's 6 decimals would round the cell size by 0.2 %
    return std::string(b);
  };
  std::string text = "ncols " + std::to_string(n) + "\nnrows " + std::to_string(n) + "\nxllcenter " +
                     num(kHome.lon_deg - 50 * cell_deg_lat) + "\nyllcenter " + num(kHome.lat_deg - 50 * cell_deg_lat) +
                     "\ncellsize " + num(cell_deg_lat) + "\n";
  for (int r = n - 1; r >= 0; --r) {
    for (int c = 0; c < n; ++c) {
      const double e = (c - 50) * 2.0 * cell_deg_lat / cell_deg_lon, nn = (r - 50) * 2.0;
      const double z = kHome.alt_m + 0.25 * e + 3.0 * std::exp(-(e * e + nn * nn) / 200.0);
      text += num(z) + (c + 1 < n ? " " : "\n");
    }
  }
  const auto grid = gis::ElevationGrid::parse_esri_ascii(text, "hill.asc");
  const CameraModel cam = thermal_camera();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ang(-5, 5), off(-15, 15), yaw(-180, 180);
  double worst = 0;
  int seen = 0;
  for (int i = 0; i < 150; ++i) {
    // One draw per statement: the order of a call's arguments is unspecified, and compilers differ.
    const double roll = ang(rng), pitch = ang(rng), heading = yaw(rng);
    const double east = off(rng), north = off(rng);
    const VehiclePose v = vehicle_at(60, roll, pitch, heading);
    const CameraPose pose = camera_pose(cam, v, {0, 90});
    gis::LatLonAlt truth = home.to_geodetic(gis::Enu{east, north, 0});
    const auto ground_h = grid.height_m(truth.lat_deg, truth.lon_deg);
    ASSERT_TRUE(ground_h) << "the test's grid must cover every point drawn (east " << east << ", north " << north << ")";
    truth.alt_m = *ground_h;
    auto px = world_to_pixel(cam, pose, truth);
    if (!px || !cam.inside(*px)) continue;
    auto back = geolocate(cam, pose, *px, grid);
    ASSERT_TRUE(back);
    ++seen;
    worst = std::max(worst, horizontal_error_m(*back, truth));
  }
  EXPECT_GT(seen, 50);
  std::printf("elevation grid: worst error %.2e m over %d points\n", worst, seen);
  EXPECT_LE(worst, 0.2) << "worst elevation-grid error " << worst << " m";
  // Flat ground at the home altitude would be far off on this hillside, looking east (uphill).
  const CameraPose pose = camera_pose(cam, vehicle_at(60, 0, 0, 90), {0, 60});
  auto flat = geolocate(cam, pose, {320, 256}, gis::FlatGround(kHome.alt_m));
  auto hill = geolocate(cam, pose, {320, 256}, grid);
  ASSERT_TRUE(flat && hill);
  EXPECT_GT(horizontal_error_m(*flat, *hill), 1.0);
}

TEST(Geolocation, ColourThermalCorrespondence) {
  CameraModel colour("colour", {768, 576}, cv::Matx33d(820, 0, 384, 0, 820, 288, 0, 0, 1), {-0.1, 0.02, 0, 0});
  Mounting m;
  m.camera_offset_ptu_m = {0, 0.15, 0};  // beside the thermal camera on the PTU
  colour.set_mounting(m);
  const CameraModel thermal = thermal_camera();
  const VehiclePose v = vehicle_at(45, 2, -3, 70);
  const PtuAngles ptu{10, 80};
  const auto tp = camera_pose(thermal, v, ptu), cp = camera_pose(colour, v, ptu);
  const gis::FlatGround ground(kHome.alt_m);
  for (cv::Point2d ut : {cv::Point2d(320, 256), cv::Point2d(40, 30), cv::Point2d(600, 480)}) {
    auto uc = correspond(thermal, tp, ut, colour, cp, ground);
    ASSERT_TRUE(uc);
    auto a = geolocate(thermal, tp, ut, ground), b = geolocate(colour, cp, *uc, ground);
    ASSERT_TRUE(a && b);
    EXPECT_LT(horizontal_error_m(*a, *b), 1e-4);
  }
}

TEST(Geolocation, PropagatedEllipseHoldsNinetyFivePercentMonteCarlo) {
  // Thesis-like noise (2.6.2: a spread of ~2.5 m at ~50 m): GPS 1 m / 1.5 m, attitude 1 deg
  // (heading 2 deg), PTU 0.5 deg, calibration 1 % focal and 3 px principal point, 1.5 px detection.
  GeolocationSigmas s;
  s.north_m = s.east_m = 1.0;
  s.down_m = 1.5;
  s.roll_deg = s.pitch_deg = 1.0;
  s.yaw_deg = 2.0;
  s.pan_deg = s.tilt_deg = 0.5;
  s.focal_rel = 0.01;
  s.principal_px = 3;
  s.pixel_px = 1.5;
  const CameraModel cam = thermal_camera();
  const gis::FlatGround ground(kHome.alt_m);
  const gis::LocalFrame home(kHome);
  std::mt19937 rng(2011);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> off(-12, 12), yaw(-180, 180), tilt(70, 90);
  int inside = 0, total = 0;
  double sum_err2 = 0;
  for (int i = 0; i < 2000; ++i) {
    const double roll = 3 * g(rng), pitch = 3 * g(rng), heading = yaw(rng);  // in this order
    const VehiclePose truth_v = vehicle_at(50, roll, pitch, heading);
    const PtuAngles truth_ptu{0, tilt(rng)};
    const CameraPose truth_pose = camera_pose(cam, truth_v, truth_ptu);
    gis::LatLonAlt truth = home.to_geodetic(gis::Enu{off(rng), off(rng), 0});
    truth.alt_m = kHome.alt_m;
    auto px = world_to_pixel(cam, truth_pose, truth);
    if (!px || !cam.inside(*px)) continue;
    // What the vehicle measures.
    VehiclePose v = truth_v;
    v.position = gis::LocalFrame(truth_v.position).to_geodetic(gis::Ned{s.north_m * g(rng), s.east_m * g(rng), s.down_m * g(rng)});
    v.roll_deg += s.roll_deg * g(rng);
    v.pitch_deg += s.pitch_deg * g(rng);
    v.yaw_deg += s.yaw_deg * g(rng);
    PtuAngles ptu = truth_ptu;
    ptu.pan_deg += s.pan_deg * g(rng);
    ptu.tilt_deg += s.tilt_deg * g(rng);
    CameraModel believed = cam;
    cv::Matx33d k = cam.camera_matrix();
    const double f = 1 + s.focal_rel * g(rng);
    k(0, 0) *= f;
    k(1, 1) *= f;
    k(0, 2) += s.principal_px * g(rng);
    k(1, 2) += s.principal_px * g(rng);
    believed.set_intrinsics(k, cam.distortion());
    const cv::Point2d measured{px->x + s.pixel_px * g(rng), px->y + s.pixel_px * g(rng)};
    auto est = geolocate_with_covariance(believed, v, ptu, measured, ground, s);
    if (!est) continue;
    const auto e = gis::LocalFrame(est->position).to_ned(truth);
    ++total;
    sum_err2 += e.n_m * e.n_m + e.e_m * e.e_m;
    if (mahalanobis2(est->cov_ne_m2(), e.n_m, e.e_m) <= -2 * std::log(0.05)) ++inside;
  }
  ASSERT_GT(total, 1500);
  const double fraction = double(inside) / total;
  std::printf("Monte Carlo: %d of %d inside the 95 %% ellipse (%.1f %%), rms error %.2f m\n", inside, total,
              100 * fraction, std::sqrt(sum_err2 / total));
  EXPECT_NEAR(fraction, 0.95, 0.03) << inside << " of " << total << " inside; rms error "
                                    << std::sqrt(sum_err2 / total) << " m";
  const double rms = std::sqrt(sum_err2 / total);
  EXPECT_GT(rms, 1.0);  // the noise is really there (thesis: ~2.5 m spread)
  EXPECT_LT(rms, 5.0);
}

TEST(Geolocation, ErrorEllipseAxes) {
  const auto e = error_ellipse(cv::Matx22d(4, 0, 0, 1), 0.95);
  EXPECT_NEAR(e.semi_major_m, 2 * std::sqrt(5.991464547), 1e-6);
  EXPECT_NEAR(e.semi_minor_m, std::sqrt(5.991464547), 1e-6);
  EXPECT_NEAR(e.bearing_deg, 0, 1e-9);
  EXPECT_NEAR(error_ellipse(cv::Matx22d(1, 0, 0, 4)).bearing_deg, 90, 1e-9);
  EXPECT_NEAR(mahalanobis2(cv::Matx22d(4, 0, 0, 1), 2, 1), 2.0, 1e-12);
}

}  // namespace
}  // namespace kestrel::vision
