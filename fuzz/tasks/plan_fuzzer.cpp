// libFuzzer target: arbitrary bytes as a QGroundControl .plan. Reading may throw PlanError (a
// core::InputError: bad input, reported to the user); anything else - a crash, a sanitizer report,
// another exception - is a bug. A plan that reads is written back and must re-read identically (the
// round trip `kestrel mission plan --out` promises).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "kestrel/tasks/plan.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::tasks;
  Plan plan;
  try {
    plan = parse_plan(std::string(reinterpret_cast<const char*>(data), size), "fuzz.plan");
  } catch (const kestrel::core::InputError&) {
    return 0;
  }
  (void)plan.hovers();
  (void)plan.first_survey();
  const std::string text = plan_to_string(plan);
  Plan again;
  try {
    again = parse_plan(text, "fuzz-written.plan");
  } catch (const kestrel::core::InputError&) {
    std::abort();  // what we write, we must read
  }
  if (plan_to_string(again) != text) std::abort();
  return 0;
}
