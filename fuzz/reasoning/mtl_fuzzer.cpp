// Fuzzes the MTL parser and monitor.
#include <cstdint>
#include <string>
#include <vector>

#include "kestrel/reasoning/mtl.hpp"

using namespace kestrel::reasoning;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> signals = {"alt_m", "scanning", "speed_mps"};
  try {
    MtlMonitor m(MtlFormula::parse(std::string(reinterpret_cast<const char*>(data), size), signals));
    for (int i = 0; i < 50; ++i) {
      std::vector<double> v = {static_cast<double>(i % 13), static_cast<double>(i % 2), static_cast<double>(i % 7)};
      m.step(i * 0.3, v);
    }
  } catch (const MtlParseError&) {
  }
  return 0;
}
