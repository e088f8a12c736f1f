// libFuzzer target: arbitrary text as a native-datamodel expression and as a <script>, compiled
// against a few variables, a host signal and a host function, then evaluated. Compilation must
// either succeed or throw LoadError; evaluation errors become error.execution, never a crash.
#include <cstddef>
#include <cstdint>
#include <string>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

namespace {

/// LoadOptions with these bindings (a designated initialiser would warn about the other fields).
kestrel::hcsm::LoadOptions with_bindings(const kestrel::hcsm::HostBindings* b) {
  kestrel::hcsm::LoadOptions o;
  o.bindings = b;
  return o;
}


std::string escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\0': out += ' '; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace kestrel::hcsm;
  static double alt_m = 12.5;
  static HostBindings bindings = [] {
    HostBindings b;
    b.signal("state.alt_m", &alt_m);
    b.function("f", [](std::span<const Value> a) { return a.empty() ? Value() : a[0]; });
    return b;
  }();
  std::string text = escape(std::string_view(reinterpret_cast<const char*>(data), size));
  std::string xml = "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"kestrel\">"
                    "<datamodel><data id=\"x\" expr=\"1\"/><data id=\"s\" expr=\"'str'\"/>"
                    "<data id=\"v\" expr=\"vec(1,2,3)\"/><data id=\"r\"/></datamodel>"
                    "<state id=\"a\"><onentry><assign location=\"r\" expr=\"" + text + "\"/></onentry>"
                    "<transition event=\"e\" cond=\"" + text + "\" target=\"b\"/></state>"
                    "<state id=\"b\"><onentry><script>" + text + "</script></onentry></state></scxml>";
  std::shared_ptr<const Chart> chart;
  try {
    chart = load_chart_text(xml, "expr.scxml", with_bindings(&bindings));
  } catch (const LoadError&) {
    return 0;
  }
  InterpreterOptions o;
  o.microstep_limit = 200;
  o.macrostep_limit = 100;
  Interpreter it(chart, o);
  it.start(Time{0});
  it.enqueue({"e", Value(3.5)});
  it.step(Time{1});
  return 0;
}
