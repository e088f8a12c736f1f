// Saliency map throughput: frames per second of SaliencyMap::update with a realistic frame (a
// 16-point footprint, a few detections) over a map of 50..500 bodies; and the same including the
// geolocation of the footprint and the detections (make_saliency_frame).
#include <benchmark/benchmark.h>

#include <random>

#include "kestrel/vision/geolocation.hpp"
#include "kestrel/vision/saliency.hpp"

namespace {

using namespace kestrel;
using namespace kestrel::vision;

const gis::LatLonAlt kHome{58.4035, 15.6850, 100.0};

struct Flight {
  CameraModel cam = CameraModel::from_fov("thermal", {640, 512}, 50);
  gis::FlatGround ground{kHome.alt_m};
  std::vector<CameraPose> poses;
  std::vector<std::vector<PixelDetection>> detections;
  explicit Flight(int frames) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> x(0, 639), y(0, 511);
    const gis::LocalFrame home(kHome);
    for (int i = 0; i < frames; ++i) {
      // Lawn-mower lines 40 m apart over 200 m x 200 m at 50 m.
      const int line = (i / 400) % 5;
      const double along = (i % 400) * 0.5 - 100;
      VehiclePose v{home.to_geodetic(gis::Enu{line * 40.0 - 80, line % 2 ? -along : along, 50}), 0, 0, line % 2 ? 180.0 : 0.0};
      poses.push_back(camera_pose(cam, v, {0, 90}));
      std::vector<PixelDetection> d;
      for (int k = 0; k < 4; ++k) {
        const double u = x(rng), w = y(rng);
        d.push_back({"person", u, w, 0.7});
      }
      detections.push_back(std::move(d));
    }
  }
};

void BM_SaliencyUpdate(benchmark::State& state) {
  static const Flight flight(2000);
  std::vector<SaliencyFrame> frames;
  for (size_t i = 0; i < flight.poses.size(); ++i)
    frames.push_back(make_saliency_frame(flight.cam, flight.poses[i], flight.ground, flight.detections[i], i * 0.1, 0.1));
  SaliencyConfig cfg;
  cfg.origin = kHome;
  // Warm the map to the requested number of bodies.
  SaliencyMap map(cfg);
  size_t i = 0;
  while (map.bodies().size() < static_cast<size_t>(state.range(0))) map.update(frames[i++ % frames.size()]);
  for (auto _ : state) {
    SaliencyFrame f = frames[i % frames.size()];
    f.observations.clear();  // keep the map's size fixed: footprints and association only
    map.update(f);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["bodies"] = static_cast<double>(map.bodies().size());
}
BENCHMARK(BM_SaliencyUpdate)->Arg(50)->Arg(500);

void BM_SaliencyFrameWithGeolocation(benchmark::State& state) {
  static const Flight flight(2000);
  SaliencyConfig cfg;
  cfg.origin = kHome;
  SaliencyMap map(cfg);
  size_t i = 0;
  for (auto _ : state) {
    const size_t k = i % flight.poses.size();
    map.update(make_saliency_frame(flight.cam, flight.poses[k], flight.ground, flight.detections[k], i * 0.1, 0.1));
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["bodies"] = static_cast<double>(map.bodies().size());
}
BENCHMARK(BM_SaliencyFrameWithGeolocation);

}  // namespace

BENCHMARK_MAIN();
