// libFuzzer target: arbitrary bytes as a marker map file (marker_map.hpp's JSON). core::InputError is
// the expected outcome for bad input; a map that parses must write itself out and read back to the
// same markers. Anything else escaping, or a crash, is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/marker_map.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace kv = kestrel::vision;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const kv::MarkerMap map = kv::MarkerMap::parse_json(text, "fuzz");
    const kv::MarkerMap back = kv::MarkerMap::parse_json(map.to_json(), "fuzz-roundtrip");
    if (back.markers().size() != map.markers().size() || back.origin_id() != map.origin_id()) __builtin_trap();
    for (const auto& [id, m] : map.markers())
      if (!back.markers().count(id) || back.markers().at(id).tvec != m.tvec) __builtin_trap();
  } catch (const kestrel::core::InputError&) {
  }
  return 0;
}
