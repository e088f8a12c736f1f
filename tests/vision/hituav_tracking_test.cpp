// Real imagery (issue 16): the learned car detector on a sequence of HIT-UAV's val split (night, 60 m,
// camera 60 degrees down, its frames 00472, 473, 475, 477, 480, 481: the train frames between them left out) feeding the tracker:
// every detected car not already tracked starts a track at its box centre (manual initialisation by
// pixel), the tracker follows it by the thermal extreme value (no colour camera, no pose: a nominal one,
// 640x512 with a 50 degree field of view — HIT-UAV publishes neither). Prints what it gives; asserts the
// floors under what was measured (docs/VISION.md "Vehicle tracker"). Skipped without the shared data.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/thermal.hpp"
#include "kestrel/vision/tracker.hpp"

namespace kestrel::vision {
namespace {

TEST(HitUavTracking, DetectorFeedsTheTrackerAcrossFrames) {
  const std::filesystem::path dir = std::filesystem::path(KESTREL_SHARED_DATA) / "thermal/hit-uav-trainval/JPEGImages";
  // Only frames of val.txt: the train frames between them trained the detector.
  std::set<std::string> val;
  std::ifstream list(dir.parent_path() / "val.txt");
  for (std::string line; std::getline(list, line);)
    val.insert(std::filesystem::path(line).stem().string());
  std::vector<std::filesystem::path> frames;
  for (int f = 472; f <= 481; ++f) {
    char name[64];
    std::snprintf(name, sizeof name, "1_60_60_0_%05d", f);
    const std::filesystem::path file = dir / (std::string(name) + ".jpg");
    if (val.count(name) && std::filesystem::exists(file)) frames.push_back(file);
  }
  if (frames.size() < 4) GTEST_SKIP() << "HIT-UAV val sequence not in " << dir;
  auto detector = make_learned_detector(LearnedDetectorConfig{std::string(KESTREL_SOURCE_DIR) + "/vision/models"});
  const CameraModel cam = CameraModel::from_fov("hit-uav", {640, 512}, 50);
  TrackerConfig cfg;
  cfg.init_every = 0;
  cfg.target_height_m = 0;
  cfg.gate_m = 6;
  VehicleTracker tracker(nullptr, {0, 0, 0}, cfg);
  const FrameMeta meta{60, 60, 0};
  int detections = 0, continued = 0, started = 0;
  std::map<std::uint32_t, int> length;
  for (size_t k = 0; k < frames.size(); ++k) {
    const ThermalFrame f = read_thermal(frames[k]);
    TrackerView v;
    v.thermal_camera = &cam;
    v.thermal = f.grey8;
    v.vehicle.position = {0, 0, 60};
    v.ptu = {0, 60};
    const std::vector<TrackerView> views{v};
    const double t = static_cast<double>(k) * 0.5;
    const auto points = tracker.step(t, views);
    for (const auto& p : points) ++length[p.track_id];
    for (const auto& d : detector->detect(f, meta, {})) {
      if (d.cls != ObjectClass::kCar) continue;
      ++detections;
      const cv::Point2d c(0.5 * (d.box.xmin + d.box.xmax), 0.5 * (d.box.ymin + d.box.ymax));
      bool tracked = false;
      for (const auto& p : points) tracked = tracked || cv::norm(p.thermal_px - c) < 0.6 * std::max(d.box.width(), d.box.height()) + 4;
      if (tracked) {
        ++continued;
      } else if (auto id = tracker.start_track(views, 0, c, t)) {
        ++started;
        ++length[*id];
      }
    }
  }
  int longest = 0;
  for (const auto& [id, n] : length) longest = std::max(longest, n);
  std::printf("HIT-UAV val 1_60_60_0_00472-00481: %zu frames, %d car detections, %d already tracked, %d tracks started, "
              "longest track %d frames\n",
              frames.size(), detections, continued, started, longest);
  EXPECT_GT(detections, 0);
  EXPECT_GE(continued, 1) << "no detection was a car the tracker already followed";
  EXPECT_GE(longest, 3);
}

}  // namespace
}  // namespace kestrel::vision
