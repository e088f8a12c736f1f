// libFuzzer target: arbitrary bytes as a run folder's telemetry_uavN.csv (the station's replay).
// Reading may throw core::InputError (bad input, reported to the user); anything else - a crash, a
// sanitizer report, another exception - is a bug. Rows that read are 7 values with finite numbers in
// time order, and the document they make serialises.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "kestrel/core/input_error.hpp"
#include "replay.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  nlohmann::json rows;
  try {
    rows = kestrel::station::parse_telemetry_csv(std::string(reinterpret_cast<const char*>(data), size), "fuzz.csv");
  } catch (const kestrel::core::InputError&) {
    return 0;
  }
  double last = -INFINITY;
  for (const auto& r : rows) {
    if (!r.is_array() || r.size() != 7) std::abort();
    for (int i : {0, 1, 2, 3, 4})
      if (!std::isfinite(r[i].get<double>())) std::abort();
    if (r[0].get<double>() < last) std::abort();
    last = r[0].get<double>();
  }
  (void)rows.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return 0;
}
