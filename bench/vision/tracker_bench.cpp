// Vehicle tracker throughput: frames per second of VehicleTracker::step on rendered 640x480 thermal and
// colour frames (one UAV, 80 m, nadir) for target sets of 1, 4 and 10 cars on a 2+2-lane road, the frames
// rendered beforehand (25 Hz, 8 s). `Track`: tracks started once, no automatic initialisation (the
// per-frame tracking cost of a target set); `TrackAndInit`: the search for new cars every 5th frame too.
// Each position's covariance is computed (numeric Jacobian over the pose, PTU and pixel sigmas).
// OpenCV single-threaded (cv::setNumThreads(0)): one core.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "kestrel/gis/import.hpp"
#include "kestrel/gis/road_network_builder.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/tracker.hpp"

namespace {

using namespace kestrel;
using namespace kestrel::vision;

const gis::LatLonAlt kCentre{58.4108, 15.6214, 50.0};
constexpr int kFrames = 200;

struct Clip {
  gis::RoadNetwork roads;
  CameraModel thermal = CameraModel::from_fov("thermal", {640, 480}, 90);
  CameraModel colour = CameraModel::from_fov("colour", {640, 480}, 90);
  std::vector<std::vector<TrackerView>> frames;

  explicit Clip(int cars) {
    // The road as a user's GeoJSON: 2+2 lanes east-west through the centre, 300 m.
    const gis::LocalFrame frame(kCentre);
    const gis::LatLonAlt w = frame.to_geodetic(gis::Enu{-150, 0, 0}), e = frame.to_geodetic(gis::Enu{150, 0, 0});
    const std::string geojson = R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{"id":"main",)"
                                R"("lanes_forward":2,"lanes_backward":2,"width_m":12.8},"geometry":{"type":"LineString","coordinates":[[)" +
                                std::to_string(w.lon_deg) + "," + std::to_string(w.lat_deg) + "],[" + std::to_string(e.lon_deg) + "," +
                                std::to_string(e.lat_deg) + "]]}}]}";
    gis::RoadNetworkBuilder builder;
    gis::ImportReport report;
    gis::read_geojson_text(geojson, "bench road", builder, report);
    roads = std::move(builder).build(report);
    Scene s;
    s.origin = kCentre;
    s.half_extent_m = 160;
    s.add_roads(roads);
    Renderer ren(s);
    const int th = ren.add_camera(thermal, Band::Thermal), co = ren.add_camera(colour, Band::Colour);
    const VehiclePose pose{{kCentre.lat_deg, kCentre.lon_deg, kCentre.alt_m + 80}, 0, 0, 0};
    const double lanes[4] = {-4.8, -1.6, 1.6, 4.8};
    for (int k = 0; k < kFrames; ++k) {
      const double t = k * 0.04;
      std::vector<SceneObject> objs;
      for (int i = 0; i < cars; ++i) {
        SceneObject o;
        o.kind = ObjectKind::Car;
        const bool east = i % 4 < 2;
        o.e_m = (east ? -60 : 60) + (i / 4) * 12.0 * (east ? 1 : -1) + (east ? 1 : -1) * (8 + i % 3) * t;
        o.n_m = lanes[i % 4];
        o.heading_deg = east ? 90 : 270;
        o.temperature_c = 60;
        o.colour_bgr = cv::Vec3b(static_cast<uchar>(40 + 50 * (i % 4)), static_cast<uchar>(200 - 40 * (i % 5)), 200);
        objs.push_back(o);
      }
      ren.set_objects(objs);
      TrackerView v;
      v.thermal_camera = &thermal;
      v.colour_camera = &colour;
      v.vehicle = pose;
      ren.render(th, pose, {}, t, v.thermal);
      ren.render(co, pose, {}, t, v.colour);
      frames.push_back({v});
    }
  }

  std::unique_ptr<VehicleTracker> tracker(bool init) const {
    TrackerConfig c;
    c.ground_alt_m = kCentre.alt_m;
    c.sigmas.pixel_px = 1;
    c.sigmas.yaw_deg = 0.3;
    c.sigmas.roll_deg = c.sigmas.pitch_deg = 0.2;
    c.sigmas.north_m = c.sigmas.east_m = 0.3;
    c.init_every = init ? 5 : 0;
    auto t = std::make_unique<VehicleTracker>(&roads, kCentre, c);
    if (!init) {  // start every car from the first frame's automatic search
      TrackerConfig once = c;
      once.init_every = 1;
      VehicleTracker seed(&roads, kCentre, once);
      for (const auto& p : seed.step(0, frames[0])) t->start_track(frames[0], 0, p.thermal_px, 0);
    }
    return t;
  }
};

const Clip& clip(int cars) {
  static std::map<int, std::unique_ptr<Clip>> clips;
  auto& c = clips[cars];
  if (!c) c = std::make_unique<Clip>(cars);
  return *c;
}

void run(benchmark::State& state, bool init) {
  cv::setNumThreads(0);
  const Clip& c = clip(static_cast<int>(state.range(0)));
  auto tracker = c.tracker(init);
  int k = 1;
  std::size_t positions = 0;
  for (auto _ : state) {
    if (k == kFrames) {
      state.PauseTiming();
      tracker = c.tracker(init);
      k = 1;
      state.ResumeTiming();
    }
    positions += tracker->step(k * 0.04, c.frames[static_cast<size_t>(k)]).size();
    ++k;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  state.counters["positions_per_frame"] = static_cast<double>(positions) / static_cast<double>(state.iterations());
}

void Track(benchmark::State& state) { run(state, false); }
void TrackAndInit(benchmark::State& state) { run(state, true); }

}  // namespace

BENCHMARK(Track)->Arg(1)->Arg(4)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK(TrackAndInit)->Arg(1)->Arg(4)->Arg(10)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
