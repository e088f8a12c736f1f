// The marker map on rendered frames: a known map of 10 markers along a corridor (floor and a tilted
// wall strip), a camera flying along it, frames rendered with blur and sensor noise; the map built
// online (eq. 3.3-3.6) drifts with the distance from the origin, the bundle adjustment brings every
// marker back within a stated bound and the error shrinks. Camera location from the map; the file's
// round trip and its errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <opencv2/calib3d.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/marker_map.hpp"
#include "kestrel/vision/markers.hpp"
#include "kestrel/vision/markers_render.hpp"

namespace kestrel::vision {
namespace {

constexpr double kSize = 0.16;

CameraModel camera() {
  return CameraModel("map", {640, 480}, cv::Matx33d(520, 0, 319.5, 0, 520, 239.5, 0, 0, 1), {-0.08, 0.01, 0, 0, 0});
}

cv::Matx33d rodrigues(const cv::Vec3d& v) {
  cv::Matx33d r;
  cv::Rodrigues(v, r);
  return r;
}
cv::Vec3d rvec_of(const cv::Matx33d& r) {
  cv::Vec3d v;
  cv::Rodrigues(r, v);
  return v;
}

// The world: markers on the floor (z up out of their faces) every 0.45 m along x in two rows, and
// a few tilted 25 degrees about x. Ids not in order of placement.
std::vector<MapMarker> world() {
  std::vector<MapMarker> out;
  const int ids[10] = {7, 3, 12, 0, 25, 9, 41, 18, 33, 5};
  for (int i = 0; i < 10; ++i) {
    const double x = 0.45 * (i / 2), y = (i % 2) * 0.5 - 0.25;
    const double tilt = (i % 3 == 2) ? 25 * CV_PI / 180 : 0;
    const cv::Matx33d r = rodrigues({0, 0, 0.4 * i}) * rodrigues({tilt, 0, 0});
    out.push_back({ids[i], kSize, rvec_of(r), {x, y, tilt > 0 ? 0.05 : 0.0}});
  }
  return out;
}

// The camera at `c` looking down, pitched forward by `pitch` (radians) about its x axis: the pose
// taking world points into the camera frame.
std::pair<cv::Vec3d, cv::Vec3d> camera_pose(const cv::Vec3d& c, double pitch, double yaw) {
  const cv::Matx33d down(1, 0, 0, 0, -1, 0, 0, 0, -1);  // columns: camera x, y, z in the world
  const cv::Matx33d r_wc = rodrigues({0, 0, yaw}) * down * rodrigues({pitch, 0, 0});
  const cv::Matx33d r_cw = r_wc.t();
  return {rvec_of(r_cw), -(r_cw * c)};
}

// Mean corner distance of the map from the truth. `aligned`: after the rigid motion that fits the
// map's corners best to the truth's (Kabsch), i.e. the error of the map's shape; otherwise in the
// origin marker's frame, where the origin's own orientation error (one marker's out-of-plane tilt
// is the least well seen part of its pose) turns the whole map about it.
double map_error(const MarkerMap& map, const std::vector<MapMarker>& truth, bool aligned) {
  const MapMarker* origin = nullptr;
  for (const auto& m : truth)
    if (m.id == map.origin_id()) origin = &m;
  const cv::Matx33d r0 = rodrigues(origin->rvec).t();
  const cv::Vec3d t0 = origin->tvec;
  std::vector<cv::Vec3d> a, b;  // truth in the origin's frame, map
  for (const auto& m : truth) {
    auto it = map.markers().find(m.id);
    if (it == map.markers().end()) continue;
    const auto c = m.corners(), e = it->second.corners();
    for (size_t k = 0; k < 4; ++k) {
      a.push_back(r0 * (c[k] - t0));
      b.push_back(e[k]);
    }
  }
  cv::Matx33d r = cv::Matx33d::eye();
  cv::Vec3d t(0, 0, 0);
  if (aligned) {
    cv::Vec3d ca(0, 0, 0), cb(0, 0, 0);
    for (size_t i = 0; i < a.size(); ++i) ca += a[i], cb += b[i];
    ca *= 1.0 / static_cast<double>(a.size());
    cb *= 1.0 / static_cast<double>(b.size());
    cv::Matx33d h = cv::Matx33d::zeros();
    for (size_t i = 0; i < a.size(); ++i) h += (b[i] - cb) * (a[i] - ca).t();
    cv::Mat w, u, vt;
    cv::SVD::compute(cv::Mat(h), w, u, vt);
    cv::Matx33d uu(u), vv(vt);
    cv::Matx33d d = cv::Matx33d::eye();
    d(2, 2) = cv::determinant(vv.t() * uu.t()) < 0 ? -1 : 1;
    r = vv.t() * d * uu.t();  // rotation taking map points onto the truth
    t = ca - r * cb;
  }
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += cv::norm(a[i] - (r * b[i] + t));
  return sum / std::max<double>(1, static_cast<double>(a.size()));
}

struct Flight {
  MarkerMap map{"DICT_6X6_250", kSize};
  std::vector<std::pair<cv::Vec3d, cv::Vec3d>> poses;
  std::vector<std::vector<MarkerObservation>> seen;
};

Flight fly(int frames, std::uint64_t seed) {
  const auto dict = MarkerDictionary::by_name("DICT_6X6_250");
  const MarkerDetector det(dict, kSize);
  const auto truth = world();
  Flight f;
  for (int i = 0; i < frames; ++i) {
    const double s = static_cast<double>(i) / (frames - 1);
    const cv::Vec3d c(-0.2 + 2.2 * s, 0.15 * std::sin(6 * s), 1.1 + 0.15 * std::cos(4 * s));
    const auto pose = camera_pose(c, 0.35 * std::sin(5 * s), 0.3 * std::sin(3 * s));
    MarkerRenderOptions opt;
    opt.seed = seed * 1000 + static_cast<std::uint64_t>(i);
    opt.supersample = 2;
    opt.noise_sigma = 3;
    const cv::Mat img = render_markers(camera(), pose.first, pose.second, dict, truth, opt);
    auto obs = det.detect(img, camera());
    f.map.add_frame(obs, camera());
    f.poses.push_back(pose);
    f.seen.push_back(std::move(obs));
  }
  return f;
}

TEST(MarkerMap, BuiltOnlineThenOptimisedOnRenderedFrames) {
  Flight f = fly(48, 1);
  const auto truth = world();
  EXPECT_GE(f.map.markers().size(), truth.size() - 1);
  // The origin is the first frame's best-conditioned marker.
  ASSERT_FALSE(f.seen[0].empty());
  EXPECT_EQ(f.map.origin_id(), choose_marker(f.seen[0], MarkerChoice::BestConditioned)->id);
  const double online = map_error(f.map, truth, true), online_frame = map_error(f.map, truth, false);
  const auto rep = f.map.optimise();
  const double optimised = map_error(f.map, truth, true), optimised_frame = map_error(f.map, truth, false);
  std::printf("map of %d markers from %d frames, mean corner error: shape %.2f mm online, %.2f mm optimised; "
              "in the origin's frame %.2f -> %.2f mm; reprojection %.3f -> %.3f px in %d iterations\n",
              rep.markers, rep.frames, online * 1000, optimised * 1000, online_frame * 1000, optimised_frame * 1000,
              rep.initial_rms_px, rep.final_rms_px, rep.iterations);
  EXPECT_GE(rep.frames, 20);
  EXPECT_LT(optimised, online);
  EXPECT_LT(optimised_frame, online_frame);
  EXPECT_LT(rep.final_rms_px, rep.initial_rms_px);
  EXPECT_LT(rep.final_rms_px, 0.5);
  EXPECT_LT(optimised, 0.0025);  // the map's shape: 2.5 mm mean corner error over a 2.3 m corridor
  EXPECT_LT(optimised_frame, 0.006);  // in the origin marker's frame

  // Locating the camera in the optimised map: centimetre-level against the truth (in the origin's frame).
  const MapMarker* origin = nullptr;
  for (const auto& m : truth)
    if (m.id == f.map.origin_id()) origin = &m;
  const cv::Matx33d r0 = rodrigues(origin->rvec).t();
  double worst = 0;
  int located = 0;
  for (size_t i = 0; i < f.seen.size(); ++i) {
    const auto p = f.map.locate(f.seen[i], camera());
    if (!p) continue;
    ++located;
    const cv::Vec3d c_true = -(rodrigues(f.poses[i].first).t() * f.poses[i].second);
    worst = std::max(worst, cv::norm(r0 * (c_true - origin->tvec) - p->position()));
  }
  std::printf("camera located in %d of %zu frames, worst position error %.1f mm\n", located, f.seen.size(), worst * 1000);
  EXPECT_GE(located, 44);
  EXPECT_LT(worst, 0.02);
}

TEST(MarkerMap, SavedAndReloaded) {
  MarkerMap map("DICT_6X6_250", 0.2);
  map.set_marker({4, 0.2, {0, 0, 0}, {0, 0, 0}});
  map.set_marker({9, 0.2, {0.1, -0.2, 0.3}, {1.5, 0.25, -0.125}});
  const auto path = (std::filesystem::temp_directory_path() / "kestrel_marker_map.json").string();
  map.save(path);
  const MarkerMap back = MarkerMap::load(path);
  EXPECT_EQ(back.origin_id(), 4);
  EXPECT_EQ(back.dictionary(), "DICT_6X6_250");
  ASSERT_EQ(back.markers().size(), 2u);
  EXPECT_LT(cv::norm(back.markers().at(9).rvec - cv::Vec3d(0.1, -0.2, 0.3)), 1e-12);
  EXPECT_LT(cv::norm(back.markers().at(9).tvec - cv::Vec3d(1.5, 0.25, -0.125)), 1e-12);
}

void expect_error(const std::string& text, const std::string& what) {
  try {
    MarkerMap::parse_json(text, "map.json");
    ADD_FAILURE() << "accepted: " << text;
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, "map.json");
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(MarkerMap, BadFilesNameTheItemAndWhatWasExpected) {
  const std::string head = R"({"format": "kestrel-marker-map", "version": 1, "dictionary": "DICT_6X6_250", "size_m": 0.2, )";
  expect_error("{", "not valid JSON");
  expect_error("[1, 2]", "a JSON object");
  expect_error(R"({"size_m": 44e444})", "not valid JSON");  // a number overflow (nlohmann's out_of_range)
  expect_error(R"({"format": "other"})", "field 'format'");
  expect_error(head + R"("origin_id": 1, "markers": []})", "non-empty array");
  expect_error(head + R"("origin_id": 1, "markers": [{"id": 1, "size_m": 0.2, "rvec": [0, 0], "tvec": [0, 0, 0]}]})",
               "markers[0]: field 'rvec' must be an array of 3 numbers");
  expect_error(head + R"("origin_id": 1, "markers": [{"id": 1, "size_m": -1, "rvec": [0, 0, 0], "tvec": [0, 0, 0]}]})",
               "markers[0]: field 'size_m' must be a positive number");
  expect_error(head + R"("origin_id": 2, "markers": [{"id": 1, "size_m": 0.2, "rvec": [0, 0, 0], "tvec": [0, 0, 0]}]})",
               "no marker 2");
  expect_error(head + R"("origin_id": 1, "markers": [{"id": 1, "size_m": 0.2, "rvec": [0, 0, 0], "tvec": [0, 0, 0]},
                                                       {"id": 1, "size_m": 0.2, "rvec": [0, 0, 0], "tvec": [0, 0, 0]}]})",
               "markers[1]: marker id 1 listed twice");
  EXPECT_THROW(MarkerMap::load("/nonexistent/map.json"), core::InputError);
}

}  // namespace
}  // namespace kestrel::vision
