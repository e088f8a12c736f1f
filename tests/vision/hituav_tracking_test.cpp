// Real imagery (issue 16): the learned car detector on the three sequences of HIT-UAV's val split with cars
// in every frame (night, 130 m, camera 30, 60 and 50 degrees down, three frames each a few frame numbers
// apart: the train frames between them are left out) feeding the tracker:
// every detected car not already tracked starts a track at its box centre (manual initialisation by
// pixel), the tracker follows it by the thermal extreme value (no colour camera, no pose: a nominal one,
// 640x512 with a 50 degree field of view — HIT-UAV publishes neither). Prints what it gives; asserts the
// floors under what was measured (40 car detections, 8 of them a car already tracked, longest track 3
// frames: docs/VISION.md "Vehicle tracker"). Skipped without the shared data.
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

struct Sequence {
  const char* prefix;  // scenario_altitude_angle_weather
  int first, last;     // frame numbers (val frames between them are taken)
  double altitude_m, angle_deg;
};

TEST(HitUavTracking, DetectorFeedsTheTrackerAcrossFrames) {
  const std::filesystem::path dir = std::filesystem::path(KESTREL_SHARED_DATA) / "thermal/hit-uav-trainval/JPEGImages";
  // Only frames of val.txt: the train frames between them trained the detector.
  std::set<std::string> val;
  std::ifstream list(dir.parent_path() / "val.txt");
  for (std::string line; std::getline(list, line);)
    val.insert(std::filesystem::path(line).stem().string());
  if (val.empty()) GTEST_SKIP() << "HIT-UAV val split not in " << dir.parent_path();
  auto detector = make_learned_detector(LearnedDetectorConfig{std::string(KESTREL_SOURCE_DIR) + "/vision/models"});
  const CameraModel cam = CameraModel::from_fov("hit-uav", {640, 512}, 50);
  int frames_total = 0, detections = 0, continued = 0, started = 0, longest = 0;
  for (const Sequence& seq : {Sequence{"1_130_30_0", 7128, 7132, 130, 30}, Sequence{"1_130_60_0", 7226, 7230, 130, 60},
                              Sequence{"1_130_50_0", 7209, 7215, 130, 50}}) {
    std::vector<std::filesystem::path> frames;
    for (int f = seq.first; f <= seq.last; ++f) {
      char name[64];
      std::snprintf(name, sizeof name, "%s_%05d", seq.prefix, f);
      const std::filesystem::path file = dir / (std::string(name) + ".jpg");
      if (val.count(name) && std::filesystem::exists(file)) frames.push_back(file);
    }
    TrackerConfig cfg;
    cfg.init_every = 0;
    cfg.target_height_m = 0;
    cfg.gate_m = 8;
    VehicleTracker tracker(nullptr, {0, 0, 0}, cfg);
    const FrameMeta meta{seq.altitude_m, seq.angle_deg, 0};
    std::map<std::uint32_t, int> length;
    for (size_t k = 0; k < frames.size(); ++k) {
      const ThermalFrame f = read_thermal(frames[k]);
      TrackerView v;
      v.thermal_camera = &cam;
      v.thermal = f.grey8;
      v.vehicle.position = {0, 0, seq.altitude_m};
      v.ptu = {0, seq.angle_deg};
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
    frames_total += static_cast<int>(frames.size());
    for (const auto& [id, n] : length) longest = std::max(longest, n);
  }
  std::printf("HIT-UAV val, 3 night sequences at 130 m: %d frames, %d car detections, %d already tracked, %d tracks "
              "started, longest track %d frames\n",
              frames_total, detections, continued, started, longest);
  EXPECT_GE(frames_total, 9);
  EXPECT_GT(detections, 0);
  EXPECT_GE(continued, 1) << "no detection was a car the tracker already followed";
  EXPECT_GE(longest, 2);
}

}  // namespace
}  // namespace kestrel::vision
