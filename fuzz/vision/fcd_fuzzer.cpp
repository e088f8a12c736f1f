// libFuzzer target: arbitrary bytes as a SUMO FCD file (`kestrel mission traffic --fcd`). InputError is bad
// input reported to the user; anything else — a crash, a sanitizer report, another exception — is a bug.
// What parses is interpolated at a few times: states stay finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/fcd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kv = kestrel::vision;
  kv::FcdLimits limits;
  limits.max_bytes = 1 << 16;
  limits.max_steps = 1000;
  limits.max_rows = 10000;
  try {
    const kv::FcdScene scene(kv::parse_fcd(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.xml", limits));
    for (double f : {0.0, 0.37, 1.0}) {
      const double t = scene.begin_s() + f * (scene.end_s() - scene.begin_s());
      for (const auto& v : scene.at(t))
        if (!std::isfinite(v.lat_deg) || !std::isfinite(v.lon_deg) || !std::isfinite(v.heading_deg)) std::abort();
    }
  } catch (const kestrel::core::InputError&) {
  }
  return 0;
}
