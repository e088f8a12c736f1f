// Synthetic sensor throughput: frames per second of Renderer::render for the thermal (640x512) and
// colour (768x576, PAL) cameras over a scene with people, cars, warm patches, a pad and roads, the
// camera moving between frames (so nothing is cached across frames but the ray grid and rasters).
// OpenCV runs single-threaded here (cv::setNumThreads(0)): the figure is for one core.
#include <benchmark/benchmark.h>

#include "kestrel/vision/render.hpp"

namespace {

using namespace kestrel;
using namespace kestrel::vision;

Scene bench_scene() {
  Scene s;
  s.origin = {58.4035, 15.6850, 100.0};
  s.seed = 3;
  s.half_extent_m = 150;
  for (int i = 0; i < 40; ++i) {
    SceneObject o;
    o.kind = static_cast<ObjectKind>(i % 5);
    o.e_m = (i % 8) * 12.0 - 42;
    o.n_m = (i / 8) * 12.0 - 24;
    o.heading_deg = i * 37.0;
    o.standing = i % 3 == 0;
    o.temperature_c = o.kind == ObjectKind::Car ? 65 : 33;
    s.objects.push_back(o);
  }
  s.roads.push_back({{{-150, 30}, {150, 30}}, 7});
  s.roads.push_back({{{20, -150}, {20, 150}}, 6});
  return s;
}

void run(benchmark::State& state, Band band, const CameraModel& cam) {
  static Renderer r(bench_scene());
  const int c = r.add_camera(cam, band);
  cv::Mat frame;
  int i = 0;
  for (auto _ : state) {
    VehiclePose v{r.to_wgs84(0, -30 + (i % 600) * 0.1, 50), 0.5, -0.5, 10};
    r.render(c, v, {0, 90}, i * 0.04, frame);
    benchmark::DoNotOptimize(frame.data);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_RenderThermal640x512(benchmark::State& state) {
  run(state, Band::Thermal,
      CameraModel("thermal", {640, 512}, cv::Matx33d(690, 0, 319.5, 0, 690, 255.5, 0, 0, 1), {-0.15, 0.04, 0, 0, 0}));
}
BENCHMARK(BM_RenderThermal640x512)->Unit(benchmark::kMillisecond);

void BM_RenderColour768x576(benchmark::State& state) {
  run(state, Band::Colour, CameraModel::from_fov("colour", {768, 576}, 50));
}
BENCHMARK(BM_RenderColour768x576)->Unit(benchmark::kMillisecond);

}  // namespace

// One core: OpenCV's own worker threads (remap, blur) are switched off.
int main(int argc, char** argv) {
  cv::setNumThreads(0);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
