// The kernel's vision node, per frame (docs/PERFORMANCE.md, kernel): VisionServices::frame — the
// synthetic thermal frame rendered from the pose, the body detector on its radiometric values,
// geolocation of the footprint and the detections, the saliency update — over the kernel tests'
// scene (tests/kernel/data/vision_scene.json: three people, a warm patch, a car), flown north at
// 20 m and 5 m/s, 5 frames per second of flight. Argument: the camera's width (height = 0.8 width).
// The node's budget is its 25 Hz period, 40 ms of node time.
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "kestrel/vision/render.hpp"
#include "kestrel/kernel/vision_node.hpp"

using namespace kestrel;

namespace {

void BM_VisionNodeFrame(benchmark::State& state) {
  cv::setNumThreads(0);
  kernel::VisionServicesConfig cfg;
  cfg.scene = vision::read_scene_json(std::string(KESTREL_SOURCE_DIR) + "/tests/kernel/data/vision_scene.json");
  const int w = static_cast<int>(state.range(0));
  cfg.camera = vision::CameraModel::from_fov("thermal", {w, w * 4 / 5}, 50);
  kernel::VisionServices s(cfg);
  const gis::LocalFrame f(cfg.scene.origin);
  int k = 0;
  for (auto _ : state) {
    kernel::VisionPoseSample p;
    p.t_s = k * 0.2;
    p.believed = p.truth = {f.to_geodetic(gis::Enu{0, (k % 141) * 1.0, 20}), 0, 0, 0};
    p.tilt_deg = -90, p.on_ground = false, p.alt_m = 20;
    benchmark::DoNotOptimize(s.frame(p.t_s, 0.2, p));
    ++k;
  }
  state.counters["detections_per_frame"] = static_cast<double>(s.detections()) / std::max(1L, s.frames());
  state.counters["bodies"] = static_cast<double>(s.map().bodies().size());
}
BENCHMARK(BM_VisionNodeFrame)->Arg(320)->Arg(640)->Unit(benchmark::kMillisecond);

}  // namespace
BENCHMARK_MAIN();
