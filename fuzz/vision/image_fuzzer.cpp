// libFuzzer target: arbitrary bytes as a thermal image file. ImageError (a core::InputError) is the
// expected outcome for bad input; anything else escaping, a crash, or an allocation beyond the
// limits (the decoder is only reached after the header passed a 1-megapixel limit here) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include <opencv2/core.hpp>

#include "kestrel/vision/image_io.hpp"
#include "kestrel/vision/thermal.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kv = kestrel::vision;
  static const bool once = [] {
    cv::setNumThreads(1);
    return true;
  }();
  (void)once;
  kv::ImageLimits limits;
  limits.max_width = limits.max_height = 2048;
  limits.max_pixels = 1 << 20;
  const std::span<const std::uint8_t> bytes(data, size);
  try {
    const cv::Mat m = kv::decode_image8(bytes, "fuzz", true, limits);
    if (m.empty() || m.type() != CV_8UC1) __builtin_trap();
  } catch (const kv::ImageError&) {
  }
  try {
    const kv::RadiometricFrame r = kv::parse_flir_radiometric(std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    if (r.raw16.empty()) __builtin_trap();
  } catch (const kv::ImageError&) {
  }
  return 0;
}
