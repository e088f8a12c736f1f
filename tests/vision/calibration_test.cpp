// Calibration from rendered images: views of a chessboard (colour) and of a warm asymmetric circle
// grid (thermal) seen by cameras with known intrinsics and distortion, rendered through the
// synthetic sensor's ground mapping; calibration must recover the camera. Extrinsics: stereo on
// simultaneous views, and the rotation from correspondences.
#include <gtest/gtest.h>

#include <random>

#include <opencv2/imgproc.hpp>

#include "kestrel/vision/calibration.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::vision {
namespace {

const gis::LatLonAlt kBoard{58.4, 15.6, 0.0};

std::vector<std::pair<VehiclePose, PtuAngles>> poses(int n, double dist_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tilt(-12, 12), yaw(-180, 180), off(-0.04, 0.04), h(0.9, 1.1);
  std::vector<std::pair<VehiclePose, PtuAngles>> out;
  const gis::LocalFrame f(kBoard);
  for (int i = 0; i < n; ++i) {
    VehiclePose v{f.to_geodetic(gis::Enu{off(rng), off(rng), dist_m * h(rng)}), tilt(rng), tilt(rng), yaw(rng)};
    out.push_back({v, PtuAngles{0, 90}});
  }
  return out;
}

TEST(Calibration, ChessboardRecoversTheColourCamera) {
  const CameraModel truth("colour", {768, 576}, cv::Matx33d(700, 0, 390, 0, 700, 280, 0, 0, 1), {-0.18, 0.05, 0.0, 0.0, 0.0});
  const Pattern p{PatternKind::Chessboard, 9, 6, 0.05};
  const cv::Mat board = pattern_image(p, 60);
  const RayGrid grid(truth);
  std::vector<cv::Mat> views;
  for (const auto& [v, ptu] : poses(14, 1.0, 3))
    views.push_back(render_calibration_view(grid, truth, board, p.spacing_m / 60, v, ptu, kBoard));
  const auto result = calibrate_camera(views, p, "colour");
  EXPECT_GE(result.used_views.size(), 8u);
  EXPECT_LT(result.rms_px, 0.5);
  const auto& k = result.camera.camera_matrix();
  EXPECT_NEAR(k(0, 0), 700, 7);
  EXPECT_NEAR(k(1, 1), 700, 7);
  EXPECT_NEAR(k(0, 2), 390, 5);
  EXPECT_NEAR(k(1, 2), 280, 5);
  // The distortion is recovered where it matters: pixels near the corner map to the same rays.
  const auto r0 = truth.ray({40, 40}), r1 = result.camera.ray({40, 40});
  EXPECT_LT(cv::norm(r0 - r1) * 700, 1.5);
}

TEST(Calibration, WarmAsymmetricCircleGridRecoversTheThermalCamera) {
  const CameraModel truth("thermal", {640, 512}, cv::Matx33d(600, 0, 318, 0, 600, 258, 0, 0, 1), {-0.25, 0.08, 0, 0, 0});
  const Pattern p{PatternKind::AsymmetricCircles, 4, 11, 0.03};
  const cv::Mat board = pattern_image(p, 40, /*inverted=*/true);  // warm circles on a cool plate
  const RayGrid grid(truth);
  std::vector<cv::Mat> views;
  for (const auto& [v, ptu] : poses(14, 0.7, 5)) {
    cv::Mat img = render_calibration_view(grid, truth, board, p.spacing_m / 40, v, ptu, kBoard);
    cv::GaussianBlur(img, img, {5, 5}, 1.2);  // thermal optics are soft
    views.push_back(img);
  }
  const auto result = calibrate_camera(views, p, "thermal");
  EXPECT_GE(result.used_views.size(), 6u);
  EXPECT_LT(result.rms_px, 0.5);
  EXPECT_NEAR(result.camera.camera_matrix()(0, 0), 600, 9);
  EXPECT_NEAR(result.camera.camera_matrix()(0, 2), 318, 6);
}

TEST(Calibration, TooFewViewsIsAClearError) {
  const Pattern p{PatternKind::Chessboard, 9, 6, 0.05};
  std::vector<cv::Mat> blank(4, cv::Mat(480, 640, CV_8U, cv::Scalar(128)));
  try {
    calibrate_camera(blank, p, "c");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("found in 0 image(s)"), std::string::npos);
  }
}

TEST(Calibration, StereoAndCorrespondenceExtrinsics) {
  CameraModel a("colour", {768, 576}, cv::Matx33d(700, 0, 384, 0, 700, 288, 0, 0, 1), {-0.1, 0.02, 0, 0, 0});
  CameraModel b("thermal", {640, 512}, cv::Matx33d(620, 0, 320, 0, 620, 256, 0, 0, 1), {-0.2, 0.05, 0, 0, 0});
  // b sits 0.12 m right of a, turned 2 degrees about the vertical of the image.
  const double ang = 2.0 * CV_PI / 180;
  const cv::Matx33d r_ab(std::cos(ang), 0, std::sin(ang), 0, 1, 0, -std::sin(ang), 0, std::cos(ang));
  Mounting ma;
  Mounting mb = mounting_from_extrinsics(ma, {r_ab, {-0.12, 0, 0}, 0});
  a.set_mounting(ma);
  b.set_mounting(mb);
  const Pattern p{PatternKind::Chessboard, 9, 6, 0.05};
  const cv::Mat board = pattern_image(p, 60);
  std::vector<cv::Mat> va, vb;
  const RayGrid ga(a), gb(b);
  for (const auto& [v, ptu] : poses(12, 1.1, 9)) {
    va.push_back(render_calibration_view(ga, a, board, p.spacing_m / 60, v, ptu, kBoard));
    vb.push_back(render_calibration_view(gb, b, board, p.spacing_m / 60, v, ptu, kBoard));
  }
  const Extrinsics x = stereo_extrinsics(a, va, b, vb, p);
  EXPECT_LT(cv::norm(x.rotation - r_ab), 3e-3);
  EXPECT_LT(cv::norm(x.translation_m - cv::Vec3d(-0.12, 0, 0)), 0.01);
  EXPECT_LT(x.rms_px, 0.5);
  // The rotation alone from pixel pairs of a distant scene (100 m away).
  std::vector<cv::Point2d> pa, pb;
  for (double u : {50.0, 300.0, 700.0})
    for (double v : {40.0, 300.0, 540.0}) {
      const cv::Vec3d xa = a.ray({u, v}) * 100.0;
      cv::Point2d q;
      ASSERT_TRUE(b.project(r_ab * xa + cv::Vec3d(-0.12, 0, 0), q));
      pa.push_back({u, v});
      pb.push_back(q);
    }
  const Extrinsics y = rotation_from_correspondences(a, pa, b, pb);
  EXPECT_LT(cv::norm(y.rotation - r_ab), 2e-3);
  EXPECT_LT(y.rms_px, 1.0);
}

}  // namespace
}  // namespace kestrel::vision
