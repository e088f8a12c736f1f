// Marker detection speed on one core (cv::setNumThreads(1)), frames decoded before timing. Frames:
// the four 640x480 DICT_6X6_250 photos of ../shared/data/aruco (singlemarkersoriginal, choriginal,
// chocclusion_original, img_00 ... img_03: 36 gold markers in the first three), cycled. The peer in
// the same run: OpenCV 4.6's cv::aruco::detectMarkers with its default parameters (no corner
// refinement). Then Kestrel's detector as shipped (full resolution, one threshold window, sub-pixel
// corners), with OpenCV's thresholds, and variants (ArUco 3 mode, detection at half size); the AprilTag photos (799x533, libapriltag); one IPPE pose.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "kestrel/vision/markers.hpp"

namespace kv = kestrel::vision;

namespace {

const std::vector<cv::Mat>& aruco_frames() {
  static const std::vector<cv::Mat> f = [] {
    std::vector<cv::Mat> v;
    for (const char* n : {"singlemarkersoriginal.jpg", "choriginal.jpg", "chocclusion_original.jpg", "img_00.jpg",
                          "img_01.jpg", "img_02.jpg", "img_03.jpg"})
      v.push_back(cv::imread(std::string(KESTREL_SHARED_DATA) + "/aruco/" + n, cv::IMREAD_GRAYSCALE));
    return v;
  }();
  return f;
}

const std::vector<cv::Mat>& april_frames() {
  static const std::vector<cv::Mat> f = [] {
    std::vector<cv::Mat> v;
    for (const char* n : {"33369213973_9d9bb4cc96_c.jpg", "34085369442_304b6bafd9_c.jpg", "34139872896_defdb2f8d9_c.jpg"})
      v.push_back(cv::imread(std::string(KESTREL_SHARED_DATA) + "/apriltag/" + n, cv::IMREAD_GRAYSCALE));
    return v;
  }();
  return f;
}

const kv::CameraModel& camera() {
  static const kv::CameraModel c("tutorial", {640, 480}, cv::Matx33d(628.158, 0, 324.099, 0, 628.156, 260.908, 0, 0, 1),
                                 {0.0995485, -0.206384, 0.00754589, 0.00336531, 0});
  return c;
}

void finish(benchmark::State& state, std::size_t markers) {
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["markers_per_frame"] = double(markers) / double(state.iterations());
}

void BM_OpenCvDefaultDetectMarkers640x480(benchmark::State& state) {
  cv::setNumThreads(1);
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_6X6_250);
  const auto params = cv::aruco::DetectorParameters::create();
  const auto& fs = aruco_frames();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    std::vector<std::vector<cv::Point2f>> corners, rejected;
    std::vector<int> ids;
    cv::aruco::detectMarkers(fs[i], dict, corners, ids, params, rejected);
    n += ids.size();
    benchmark::DoNotOptimize(ids.data());
    i = (i + 1) % fs.size();
  }
  finish(state, n);
}
BENCHMARK(BM_OpenCvDefaultDetectMarkers640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Kestrel's detector: corners only, or with both IPPE poses of every marker.
void run(benchmark::State& state, const kv::MarkerDetector::Options& opt, bool pose) {
  cv::setNumThreads(1);
  const kv::MarkerDetector det(kv::MarkerDictionary::by_name("DICT_6X6_250"), 0.05, opt);
  const auto& fs = aruco_frames();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    const auto obs = pose ? det.detect(fs[i], camera()) : det.detect_corners(fs[i]);
    n += obs.size();
    benchmark::DoNotOptimize(obs.data());
    i = (i + 1) % fs.size();
  }
  finish(state, n);
}

void BM_KestrelDefault640x480(benchmark::State& state) { run(state, {}, false); }
BENCHMARK(BM_KestrelDefault640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_KestrelDefaultWithPoses640x480(benchmark::State& state) { run(state, {}, true); }
BENCHMARK(BM_KestrelDefaultWithPoses640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Kestrel's pipeline with OpenCV's thresholds (windows 3, 13, 23 px, offset 7): what the tuned
// defaults save.
kv::MarkerDetector::Options opencv_thresholds() {
  kv::MarkerDetector::Options o;
  o.adaptive_win_min = 3;
  o.adaptive_win_max = 23;
  o.adaptive_win_step = 10;
  o.adaptive_constant = 7;
  return o;
}
void BM_KestrelOpenCvThresholds640x480(benchmark::State& state) { run(state, opencv_thresholds(), false); }
BENCHMARK(BM_KestrelOpenCvThresholds640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_KestrelAruco3Mode640x480(benchmark::State& state) {
  kv::MarkerDetector::Options o;
  o.aruco3 = true;
  o.low_contrast_retry = false;  // one pass, as measured in docs/PERFORMANCE.md (it finds few markers here)
  run(state, o, false);
}
BENCHMARK(BM_KestrelAruco3Mode640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_KestrelDownscale2_640x480(benchmark::State& state) {
  kv::MarkerDetector::Options o;
  o.downscale = 2;
  run(state, o, false);
}
BENCHMARK(BM_KestrelDownscale2_640x480)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_AprilTag36h11_799x533(benchmark::State& state) {
  cv::setNumThreads(1);
  const kv::MarkerDetector det(kv::MarkerDictionary::by_name("DICT_APRILTAG_36h11"), 0.1);
  const auto& fs = april_frames();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    const auto obs = det.detect_corners(fs[i]);
    n += obs.size();
    benchmark::DoNotOptimize(obs.data());
    i = (i + 1) % fs.size();
  }
  finish(state, n);
}
BENCHMARK(BM_AprilTag36h11_799x533)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_IppePoseOneMarker(benchmark::State& state) {
  cv::setNumThreads(1);
  const kv::MarkerDetector det(kv::MarkerDictionary::by_name("DICT_6X6_250"), 0.05);
  auto obs = det.detect_corners(aruco_frames()[0]);
  for (auto _ : state) {
    det.estimate_pose(obs[0], camera());
    benchmark::DoNotOptimize(obs[0].best.tvec[0]);
  }
}
BENCHMARK(BM_IppePoseOneMarker)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
