// libFuzzer target: arbitrary bytes as an SCXML document. Loading must either succeed or throw
// LoadError; a loaded chart is then run for a few events in virtual time (native/null datamodels
// only: ECMAScript scripts may loop forever by design).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kestrel::hcsm;
  std::string_view xml(reinterpret_cast<const char*>(data), size);
  std::shared_ptr<const Chart> chart;
  try {
    chart = load_chart_text(xml, "fuzz.scxml");
  } catch (const LoadError&) {
    return 0;
  }
  if (chart->datamodel() == "ecmascript") return 0;
  InterpreterOptions o;
  o.microstep_limit = 200;
  o.macrostep_limit = 1000;
  o.instant_microstep_limit = 20000;
  Interpreter it(chart, o);
  it.start(Time{0});
  for (const char* e : {"e", "a.b", "error.execution", "done.state.x"}) {
    it.enqueue({e, {}});
    it.step(Time{1000});
  }
  it.step(Time{10'000'000});
  (void)it.configuration();
  return 0;
}
