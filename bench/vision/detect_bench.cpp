// Detection speed on one core: frames decoded before timing (decoding is benchmarked on its own),
// cv::setNumThreads(1). Frames: the 18 HIT-UAV test frames, 640x512 8-bit, cycled.
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/detect_thesis.hpp"
#include "kestrel/vision/image_io.hpp"

namespace kv = kestrel::vision;

namespace {

std::vector<std::filesystem::path> frame_paths() {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(std::string(KESTREL_SHARED_DATA) + "/thermal/hit-uav/JPEGImages"))
    out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

const std::vector<kv::ThermalFrame>& frames() {
  static const std::vector<kv::ThermalFrame> f = [] {
    std::vector<kv::ThermalFrame> v;
    for (const auto& p : frame_paths()) v.push_back({kv::read_image8(p, true), {}});
    return v;
  }();
  return f;
}

void run(benchmark::State& state, kv::Detector& det, bool with_meta) {
  cv::setNumThreads(1);
  const auto& fs = frames();
  std::size_t i = 0, n = 0;
  for (auto _ : state) {
    const auto d = det.detect(fs[i], with_meta ? std::optional<kv::FrameMeta>(kv::FrameMeta{100, 60}) : std::nullopt, {});
    n += d.size();
    benchmark::DoNotOptimize(d.data());
    i = (i + 1) % fs.size();
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["detections_per_frame"] = double(n) / double(state.iterations());
}

void BM_LearnedDetect640x512(benchmark::State& state) {
  auto det = kv::make_learned_detector(kv::LearnedDetectorConfig{std::string(KESTREL_SOURCE_DIR) + "/vision/models"});
  run(state, *det, false);
}
BENCHMARK(BM_LearnedDetect640x512)->Unit(benchmark::kMillisecond)->MinTime(3.0);

// Another model beside the shipped one in the same run (the VM's speed drifts between runs):
// KESTREL_BENCH_DETECTOR=STEM (STEM.onnx + STEM.json), e.g. an earlier model checked out to /tmp.
void BM_LearnedDetectOther640x512(benchmark::State& state) {
  const char* stem = std::getenv("KESTREL_BENCH_DETECTOR");
  if (!stem || !*stem) {
    state.SkipWithError("KESTREL_BENCH_DETECTOR is not set");
    return;
  }
  auto det = kv::make_learned_detector(std::filesystem::path(stem));
  run(state, *det, false);
}
BENCHMARK(BM_LearnedDetectOther640x512)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_ThesisDetect640x512(benchmark::State& state) {
  auto det = kv::make_thesis_detector();
  run(state, *det, true);
}
BENCHMARK(BM_ThesisDetect640x512)->Unit(benchmark::kMillisecond)->MinTime(3.0);

void BM_DecodeJpeg640x512(benchmark::State& state) {
  cv::setNumThreads(1);
  std::vector<std::string> bytes;
  for (const auto& p : frame_paths()) bytes.push_back(kv::read_file_bytes(p));
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& b = bytes[i];
    const cv::Mat m = kv::decode_image8({reinterpret_cast<const std::uint8_t*>(b.data()), b.size()}, "frame", true);
    benchmark::DoNotOptimize(m.data);
    i = (i + 1) % bytes.size();
  }
  state.counters["frames_per_s"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeJpeg640x512)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
