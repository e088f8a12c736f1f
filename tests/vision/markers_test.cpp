// Marker detection on the real photos of ../shared/data/aruco (OpenCV contrib's tutorial images,
// gold corners from OpenCV's own test) and ../shared/data/apriltag (AprilTag 3's regression images
// and their expected detections): every gold marker found has all four corners within 1.5 px of the
// gold table, and most gold markers are found (the counts are printed and asserted). Then the pose:
// IPPE's two solutions on a rendered marker of known pose, the ambiguity test, the marker choice,
// a GridBoard pose against the per-marker poses; and the dictionaries' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/markers.hpp"
#include "kestrel/vision/markers_render.hpp"

namespace kestrel::vision {
namespace {

const std::string kAruco = std::string(KESTREL_SHARED_DATA) + "/aruco/";
const std::string kApril = std::string(KESTREL_SHARED_DATA) + "/apriltag/";

struct Gold {
  int id;
  std::array<cv::Point2f, 4> c;
};

std::map<std::string, std::vector<Gold>> aruco_gold() {
  std::ifstream in(kAruco + "gold_corners.csv");
  std::map<std::string, std::vector<Gold>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::stringstream ss(line);
    std::string image, dict, f;
    std::getline(ss, image, ',');
    std::getline(ss, dict, ',');
    Gold g{};
    std::getline(ss, f, ',');
    g.id = std::stoi(f);
    for (auto& p : g.c) {
      std::getline(ss, f, ',');
      p.x = std::stof(f);
      std::getline(ss, f, ',');
      p.y = std::stof(f);
    }
    out[image].push_back(g);
  }
  return out;
}

std::vector<Gold> april_gold(const std::string& txt) {
  std::ifstream in(txt);
  std::vector<Gold> out;
  std::string line;
  while (std::getline(in, line)) {
    Gold g{};
    if (std::sscanf(line.c_str(), "%d, (%f %f), (%f %f), (%f %f), (%f %f)", &g.id, &g.c[0].x, &g.c[0].y, &g.c[1].x,
                    &g.c[1].y, &g.c[2].x, &g.c[2].y, &g.c[3].x, &g.c[3].y) == 9)
      out.push_back(g);
  }
  return out;
}

cv::Point2f centre(const std::array<cv::Point2f, 4>& c) { return (c[0] + c[1] + c[2] + c[3]) * 0.25f; }

struct Score {
  int gold = 0, found = 0, extra = 0, over = 0;  // over: corners more than 1.5 px from the gold
  double worst_px = 0;
};

// Each gold marker matched to the detection of the same id nearest its centre (within half its
// side); `order` maps our corner k to the gold table's corner order[k].
Score score(const std::vector<MarkerObservation>& det, const std::vector<Gold>& gold, std::array<int, 4> order) {
  Score s;
  s.gold = static_cast<int>(gold.size());
  std::vector<bool> used(det.size(), false);
  for (const auto& g : gold) {
    const double side = cv::norm(g.c[0] - g.c[1]);
    int best = -1;
    double best_d = side / 2;
    for (size_t i = 0; i < det.size(); ++i) {
      if (det[i].id != g.id || used[i]) continue;
      const double d = cv::norm(centre(det[i].corners) - centre(g.c));
      if (d < best_d) best_d = d, best = static_cast<int>(i);
    }
    if (best < 0) continue;
    used[static_cast<size_t>(best)] = true;
    ++s.found;
    for (size_t k = 0; k < 4; ++k) {
      const double e = cv::norm(det[static_cast<size_t>(best)].corners[k] - g.c[static_cast<size_t>(order[k])]);
      s.worst_px = std::max(s.worst_px, e);
      s.over += e > 1.5 ? 1 : 0;
    }
  }
  for (bool u : used) s.extra += u ? 0 : 1;
  return s;
}

TEST(Markers, ArucoPhotosMatchTheGoldCorners) {
  const auto gold = aruco_gold();
  const MarkerDetector det(MarkerDictionary::by_name("DICT_6X6_250"), 0.05);
  int total_gold = 0, total_found = 0;
  for (const char* image : {"singlemarkersoriginal.jpg", "choriginal.jpg", "chocclusion_original.jpg"}) {
    const cv::Mat img = cv::imread(kAruco + image, cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << image;
    const Score s = score(det.detect_corners(img), gold.at(image), {0, 1, 2, 3});
    std::printf("%s: %d of %d gold markers found, worst corner %.2f px, %d others\n", image, s.found, s.gold, s.worst_px,
                s.extra);
    EXPECT_LE(s.worst_px, 1.5) << image;
    total_gold += s.gold;
    total_found += s.found;
    if (std::string(image) == "singlemarkersoriginal.jpg") {
      EXPECT_EQ(s.found, 6);
    }
  }
  EXPECT_GE(total_found, total_gold - 2);
}

// The gold rows of this board were written for opencv_extra's gboriginal.jpg; the photo here is the
// contrib copy (PNG). They are OpenCV's unrefined contour corners (whole pixels: with refinement off
// the median deviation is 0.000 px), so the refined corners sit up to a pixel or so from them (on
// rendered markers refinement brings the error from 0.68 to 0.17 px, SubPixelRefinement... below).
TEST(Markers, CustomDictionaryGridBoardPhoto) {
  const auto gold = aruco_gold();
  const cv::Mat img = cv::imread(kAruco + "gboriginal.png", cv::IMREAD_GRAYSCALE);
  ASSERT_FALSE(img.empty());
  const auto dict = MarkerDictionary::from_file(kAruco + "tutorial_dict.yml");
  const Score s = score(MarkerDetector(dict, 0.04).detect_corners(img), gold.at("gboriginal.jpg"), {0, 1, 2, 3});
  std::printf("gboriginal.png: %d of %d gold markers found, worst corner %.2f px, %d corners over 1.5 px, %d others\n",
              s.found, s.gold, s.worst_px, s.over, s.extra);
  EXPECT_EQ(s.found, 35);
  EXPECT_LE(s.over, 1);
  EXPECT_LE(s.worst_px, 2.0);
  MarkerDetector::Options raw;
  raw.subpix_window = 0;
  const Score r = score(MarkerDetector(dict, 0.04, raw).detect_corners(img), gold.at("gboriginal.jpg"), {0, 1, 2, 3});
  std::printf("gboriginal.png, unrefined: %d found, worst corner %.2f px\n", r.found, r.worst_px);
  EXPECT_EQ(r.found, 35);
  EXPECT_LE(r.worst_px, 1.5);
}

TEST(Markers, AprilTagPhotosMatchTheGoldCorners) {
  const MarkerDetector det(MarkerDictionary::by_name("DICT_APRILTAG_36h11"), 0.1);
  int total_gold = 0, total_found = 0;
  for (const char* stem : {"33369213973_9d9bb4cc96_c", "34085369442_304b6bafd9_c", "34139872896_defdb2f8d9_c"}) {
    const cv::Mat img = cv::imread(kApril + stem + ".jpg", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty()) << stem;
    const auto gold = april_gold(kApril + stem + ".txt");
    ASSERT_FALSE(gold.empty()) << stem;
    // The gold table lists libapriltag's corners as it stores them (counter-clockwise from the
    // tag's bottom-left); ours are OpenCV's (clockwise from the top-left): corner k = gold 3 - k.
    const Score s = score(det.detect_corners(img), gold, {3, 2, 1, 0});
    std::printf("%s: %d of %d gold tags found, worst corner %.2f px, %d others\n", stem, s.found, s.gold, s.worst_px,
                s.extra);
    EXPECT_LE(s.worst_px, 1.5) << stem;
    total_gold += s.gold;
    total_found += s.found;
  }
  EXPECT_GE(total_found, total_gold - 2);
}

TEST(Markers, ALowContrastFrameIsLookedAtAgainWithOpenCvsThresholds) {
  // One 6x6 marker whose black and white cells differ by 24 grey levels (a dim frame): the fast
  // thresholds (offset 20) see nothing; the retry with OpenCV's defaults (offset 7) finds it.
  const auto dict = MarkerDictionary::by_name("DICT_6X6_250");
  cv::Mat marker;
  cv::aruco::drawMarker(cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250), 17, 160, marker, 1);
  cv::Mat frame(480, 640, CV_8U, cv::Scalar(255));
  marker.copyTo(frame(cv::Rect(240, 160, 160, 160)));
  frame.convertTo(frame, CV_8U, 24.0 / 255, 100);  // black 100, white 124
  MarkerDetector::Options one_pass;
  one_pass.low_contrast_retry = false;
  EXPECT_TRUE(MarkerDetector(dict, 0.1, one_pass).detect_corners(frame).empty());
  const auto found = MarkerDetector(dict, 0.1).detect_corners(frame);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_EQ(found[0].id, 17);
  EXPECT_LT(cv::norm(cv::Point2d(found[0].corners[0]) - cv::Point2d(239.5, 159.5)), 1.5);
}

TEST(Markers, UnknownDictionaryListsTheKnownOnes) {
  try {
    MarkerDictionary::by_name("DICT_9X9_7");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, "--dict");
    EXPECT_NE(e.expected.find("DICT_6X6_250"), std::string::npos);
    EXPECT_NE(e.expected.find("DICT_APRILTAG_36h11"), std::string::npos);
    EXPECT_NE(e.expected.find("DICT_9X9_7"), std::string::npos);
  }
  EXPECT_EQ(MarkerDictionary::by_name("DICT_APRILTAG_36h11").size, 587);
  EXPECT_TRUE(MarkerDictionary::by_name("DICT_APRILTAG_36h11").apriltag);
  EXPECT_EQ(MarkerDictionary::by_name("DICT_5X5_100").marker_bits, 5);
}

CameraModel camera() {
  return CameraModel("test", {640, 480}, cv::Matx33d(600, 0, 319.5, 0, 600, 239.5, 0, 0, 1), {-0.12, 0.03, 0.001, -0.001, 0});
}

// A marker facing the camera, turned by these angles (degrees) about the camera's x, y and z.
cv::Vec3d rot(double ax_deg, double ay_deg, double az_deg) {
  cv::Matx33d r;
  cv::Rodrigues(cv::Vec3d(0, 0, az_deg * CV_PI / 180), r);
  cv::Matx33d rx, ry;
  cv::Rodrigues(cv::Vec3d(ax_deg * CV_PI / 180, 0, 0), rx);
  cv::Rodrigues(cv::Vec3d(0, ay_deg * CV_PI / 180, 0), ry);
  // Then half a turn about x, so that the marker's face (its z axis) looks back at the camera.
  const cv::Matx33d flip(1, 0, 0, 0, -1, 0, 0, 0, -1);
  cv::Vec3d v;
  cv::Rodrigues(rx * ry * r * flip, v);
  return v;
}

double angle_deg(const cv::Vec3d& a, const cv::Vec3d& b) {
  cv::Matx33d ra, rb;
  cv::Rodrigues(a, ra);
  cv::Rodrigues(b, rb);
  cv::Vec3d d;
  cv::Rodrigues(ra.t() * rb, d);
  return cv::norm(d) * 180 / CV_PI;
}

// A marker in the camera's own frame (the camera pose is the identity).
std::vector<MarkerObservation> seen(const MarkerDetector& det, const std::vector<MapMarker>& m, std::vector<RenderedMarker>& truth,
                                    MarkerRenderOptions opt = {}) {
  const cv::Mat img = render_markers(camera(), {0, 0, 0}, {0, 0, 0}, det.dictionary(), m, opt, &truth);
  return det.detect(img, camera());
}

TEST(Markers, PoseOfARenderedMarkerAndItsMirrorSolution) {
  const MarkerDetector det(MarkerDictionary::by_name("DICT_6X6_250"), 0.12);
  const MapMarker truth_m{23, 0.12, rot(35, 10, 20), {0.05, -0.03, 0.7}};
  std::vector<RenderedMarker> truth;
  const auto obs = seen(det, {truth_m}, truth);
  ASSERT_EQ(obs.size(), 1u);
  EXPECT_EQ(obs[0].id, 23);
  double worst = 0;
  for (size_t k = 0; k < 4; ++k) worst = std::max(worst, cv::norm(cv::Point2d(obs[0].corners[k]) - truth[0].corners[k]));
  std::printf("rendered marker: worst corner %.3f px, best %.3f px, alternative %.3f px\n", worst,
              obs[0].best.reprojection_px, obs[0].alternative.reprojection_px);
  EXPECT_LT(worst, 0.35);
  EXPECT_LT(cv::norm(obs[0].best.tvec - truth_m.tvec), 0.004);
  EXPECT_LT(angle_deg(obs[0].best.rvec, truth_m.rvec), 1.0);
  EXPECT_FALSE(obs[0].ambiguous);
  // The mirror solution: about the same distance, the tilt flipped about the line of sight.
  EXPECT_GT(angle_deg(obs[0].alternative.rvec, truth_m.rvec), 20.0);
  EXPECT_GT(obs[0].alternative.reprojection_px, 2 * obs[0].best.reprojection_px);
}

TEST(Markers, SmallFrontalMarkerIsAmbiguous) {
  const MarkerDetector det(MarkerDictionary::by_name("DICT_6X6_250"), 0.12);
  std::vector<RenderedMarker> truth;
  const auto obs = seen(det, {MapMarker{5, 0.12, rot(4, 0, 0), {0.0, 0.0, 3.5}}}, truth);
  ASSERT_EQ(obs.size(), 1u);
  std::printf("frontal marker at 3.5 m: best %.3f px, alternative %.3f px\n", obs[0].best.reprojection_px,
              obs[0].alternative.reprojection_px);
  EXPECT_TRUE(obs[0].ambiguous);
}

TEST(Markers, SubPixelRefinementIsCloserToTheTruthThanTheContour) {
  MarkerDetector::Options raw;
  raw.subpix_window = 0;
  const MarkerDetector refined(MarkerDictionary::by_name("DICT_6X6_250"), 0.1), contour(MarkerDictionary::by_name("DICT_6X6_250"), 0.1, raw);
  double e_ref = 0, e_raw = 0;
  int n = 0;
  for (int i = 0; i < 6; ++i) {
    const std::vector<MapMarker> m{{i, 0.1, rot(20 + 5 * i, -10 + 4 * i, 15 * i), {-0.1 + 0.04 * i, 0.02, 0.45 + 0.1 * i}}};
    MarkerRenderOptions opt;
    opt.seed = static_cast<std::uint64_t>(i + 1);
    std::vector<RenderedMarker> truth;
    const cv::Mat img = render_markers(camera(), {0, 0, 0}, {0, 0, 0}, refined.dictionary(), m, opt, &truth);
    const auto a = refined.detect_corners(img), b = contour.detect_corners(img);
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    for (size_t k = 0; k < 4; ++k) {
      e_ref += cv::norm(cv::Point2d(a[0].corners[k]) - truth[0].corners[k]);
      e_raw += cv::norm(cv::Point2d(b[0].corners[k]) - truth[0].corners[k]);
      ++n;
    }
  }
  std::printf("mean corner error: refined %.3f px, contour %.3f px\n", e_ref / n, e_raw / n);
  EXPECT_LT(e_ref, e_raw);
  EXPECT_LT(e_ref / n, 0.2);
}

TEST(Markers, ChoiceOfMarkerLargestOrBestConditioned) {
  const MarkerDetector det(MarkerDictionary::by_name("DICT_6X6_250"), 0.12);
  std::vector<RenderedMarker> truth;
  // Marker 1: near and frontal (large, but a flat view is the ambiguous one); marker 2: farther, tilted.
  const auto obs = seen(det, {MapMarker{1, 0.12, rot(2, 0, 0), {-0.12, 0, 1.4}}, MapMarker{2, 0.12, rot(45, 0, 0), {0.2, 0, 1.6}}}, truth);
  ASSERT_EQ(obs.size(), 2u);
  EXPECT_EQ(choose_marker(obs, MarkerChoice::Largest)->id, 1);
  std::printf("marker 1 ambiguous %d ratio %.2f; marker 2 ambiguous %d ratio %.2f\n", obs[0].ambiguous,
              obs[0].alternative.reprojection_px / obs[0].best.reprojection_px, obs[1].ambiguous,
              obs[1].alternative.reprojection_px / obs[1].best.reprojection_px);
  EXPECT_EQ(choose_marker(obs, MarkerChoice::BestConditioned)->id, 2);
  EXPECT_EQ(choose_marker({}, MarkerChoice::Largest), nullptr);
  // Options::ids keeps only the listed markers.
  MarkerDetector::Options only2;
  only2.ids = {2};
  const MarkerDetector det2(MarkerDictionary::by_name("DICT_6X6_250"), 0.12, only2);
  const auto obs2 = seen(det2, {MapMarker{1, 0.12, rot(2, 0, 0), {-0.12, 0, 1.4}}, MapMarker{2, 0.12, rot(45, 0, 0), {0.2, 0, 1.6}}}, truth);
  ASSERT_EQ(obs2.size(), 1u);
  EXPECT_EQ(obs2[0].id, 2);
}

TEST(Markers, GridBoardPoseFromAllItsMarkers) {
  const MarkerDetector det(MarkerDictionary::by_name("DICT_6X6_250"), 0.04);
  const MarkerBoard board = MarkerBoard::grid(4, 3, 0.04, 0.02, 10);
  ASSERT_EQ(board.corners.size(), 12u);
  // The board's markers placed at the board's pose (board frame -> camera).
  const cv::Vec3d rb = rot(30, -15, 10);
  cv::Matx33d r;
  cv::Rodrigues(rb, r);
  const cv::Vec3d tb = cv::Vec3d(0.01, 0.01, 0.5) - r * cv::Vec3d(0.11, 0.08, 0);  // the board's centre ahead
  std::vector<MapMarker> ms;
  for (const auto& [id, c] : board.corners) {
    const cv::Vec3d centre = (cv::Vec3d(c[0].x, c[0].y, 0) + cv::Vec3d(c[2].x, c[2].y, 0)) * 0.5;
    ms.push_back({id, 0.04, rb, r * centre + tb});
  }
  std::vector<RenderedMarker> truth;
  const auto obs = seen(det, ms, truth);
  ASSERT_EQ(obs.size(), 12u);
  const auto pose = estimate_board_pose(board, obs, camera());
  ASSERT_TRUE(pose);
  EXPECT_EQ(pose->markers_used, 12);
  EXPECT_LT(cv::norm(pose->tvec - tb), 0.002);
  EXPECT_LT(angle_deg(pose->rvec, rb), 0.3);
  EXPECT_LT(pose->reprojection_px, 0.3);
  // Better than any single marker's own pose.
  double worst_single = 0;
  for (const auto& o : obs) worst_single = std::max(worst_single, angle_deg(o.best.rvec, rb));
  EXPECT_LT(angle_deg(pose->rvec, rb), worst_single);
  EXPECT_FALSE(estimate_board_pose(MarkerBoard::grid(2, 2, 0.04, 0.02, 100), obs, camera()));
}

TEST(Markers, CustomDictionaryFileErrors) {
  const auto dir = std::filesystem::temp_directory_path() / "kestrel_markers_dict";
  std::filesystem::create_directories(dir);
  const auto bad = (dir / "bad_dict.yml").string();
  std::ofstream(bad) << "%YAML:1.0\nnmarkers: 2\nmarkersize: 4\nmarker_0: \"0101010101010101\"\nmarker_1: \"01\"\n";
  try {
    MarkerDictionary::from_file(bad);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, bad);
    EXPECT_NE(e.expected.find("marker_1"), std::string::npos) << e.what();
  }
  EXPECT_THROW(MarkerDictionary::from_file((dir / "missing.yml").string()), core::InputError);
  const auto garbage = (dir / "garbage.yml").string();
  std::ofstream(garbage) << "%YAML:1.0\nnmarkers: [1, {\n";
  EXPECT_THROW(MarkerDictionary::from_file(garbage), core::InputError);
}

}  // namespace
}  // namespace kestrel::vision
