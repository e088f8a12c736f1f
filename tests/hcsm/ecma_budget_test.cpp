// The ECMAScript operation budget: scripts, conditions and expressions that never end become
// error.execution after a counted number of loop iterations and calls (deterministic, no clock), and
// ordinary code — loops that end, strings and regular expressions that look like loops, strict
// functions — runs unchanged.
#include <gtest/gtest.h>

#include <sstream>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

using namespace kestrel::hcsm;

namespace {

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '&') out += "&amp;";
    else if (c == '"') out += "&quot;";
    else out += c;
  }
  return out;
}

/// Runs `script` in a <script> on entry; the chart ends in "ok" when the script completed, in
/// "stopped" (with the error's reason in `err`) when it raised error.execution.
std::unique_ptr<Interpreter> run_script(const std::string& script, uint64_t budget, const std::string& cond = "true") {
  std::string chart = R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="ecmascript" initial="s">
  <datamodel><data id="out" expr="0"/><data id="err" expr="''"/></datamodel>
  <state id="s">
    <onentry><script>)" + escape(script) + R"(</script><raise event="done"/></onentry>
    <transition event="error.execution" target="stopped"><assign location="err" expr="_event.data.reason"/></transition>
    <transition event="done" cond=")" + escape(cond) + R"(" target="ok"/>
  </state>
  <final id="ok"/>
  <final id="stopped"/>
</scxml>)";
  InterpreterOptions o;
  o.script_budget = budget;
  auto it = std::make_unique<Interpreter>(load_chart_text(chart, "budget.scxml"), o);
  it->start(Time{0});
  return it;
}

class NeverEnds : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(NeverEnds, BecomesErrorExecution) {
  auto it = run_script(GetParam(), 20000);
  ASSERT_TRUE(it->finished());
  EXPECT_EQ(it->done_state().value_or(""), "stopped") << GetParam();
  EXPECT_NE(it->variable("err")->as_string().find("execution budget of 20000 operations"), std::string::npos)
      << it->variable("err")->as_string();
}

INSTANTIATE_TEST_SUITE_P(
    Loops, NeverEnds,
    ::testing::Values("while (true) {}", "for (;;) {}", "for (var i = 0; ; i++) {}", "do {} while (1)",
                      "var i = 0; while (i >= 0) i++;", "for (var i = 0; i >= 0; i++) out = i;",
                      "while (true) { try { while (true) {} } catch (e) {} }",
                      "function f() { try { f(); } catch (e) { f(); } } f();",
                      "[1, 2, 3].forEach(function g(x) { while (x) {} });",
                      "var o = { get x() { return 1; } }; while (o.x) {}",
                      "eval('while (true) {}');", "new Function('for (;;) {}')();",
                      "(function () {}).constructor('while (1) {}')();",
                      "function spin() {\n  'use strict';\n  while (true) {}\n}\nspin();",
                      // a non-ASCII name before '/': division, so the loop after it is still seen
                      "var \u00e9t\u00e9 = 4; var q = \u00e9t\u00e9 / 2; while (q) {}"));

TEST(EcmaBudget, ConditionThatNeverEndsIsErrorExecution) {
  auto it = run_script("out = 1;", 5000, "(function () { while (true) {} })()");
  EXPECT_EQ(it->done_state().value_or(""), "stopped");
}

TEST(EcmaBudget, OrdinaryCodeRunsUnchanged) {
  const char* script = R"(
    var text = "while (true) {} for (;;) {}";   // loops in strings are not code
    var re = /for\(;;\)\/x/;                      // nor in regular expressions
    function add(n) {
      'use strict';
      var s = 0;
      for (var i = 1; i <= n; i++) { s += i; }  // 1000 iterations, well inside the budget
      return s;
    }
    var k = 0;
    do { k++; } while (k < 10 /* ten */);
    var keys = 0;
    for (var key in { a: 1, b: 2 }) keys++;
    var strict = (function () { 'use strict'; return this === undefined; })();
    out = add(1000) + k + keys + (re.test('for(;;)/x') ? 1 : 0) + (text.length === 27 ? 1 : 0) + (strict ? 1 : 0);
    out = out + eval('1 + 2') + new Function('a', 'b', 'return a * b')(2, 3);
    var café = 8; out = out + café / 2 / 4;  // a non-ASCII name, then divisions, not a regex
  )";
  auto it = run_script(script, 20000);
  EXPECT_EQ(it->done_state().value_or(""), "ok") << it->variable("err")->as_string();
  EXPECT_EQ(it->variable("out")->as_int(), 500500 + 10 + 2 + 1 + 1 + 1 + 3 + 6 + 1);
}

TEST(EcmaBudget, TheBudgetIsPerEvaluationAndCounted) {
  // 3000 iterations, two operations each (the tick and Duktape's check of the native call to it):
  // over a budget of 5000, inside one of 7000; the same verdict on every run.
  const char* script = "for (var i = 0; i < 3000; i++) { out = i; }";
  EXPECT_EQ(run_script(script, 5000)->done_state().value_or(""), "stopped");
  EXPECT_EQ(run_script(script, 7000)->done_state().value_or(""), "ok");
  EXPECT_EQ(run_script(script, 0)->done_state().value_or(""), "ok");  // 0: no limit
  // the counter starts afresh for each evaluation: two scripts of 1500 iterations under 4000
  auto it = run_script("for (var i = 0; i < 1500; i++) {}", 4000, "(function () { for (var j = 0; j < 1500; j++) {} return true; })()");
  EXPECT_EQ(it->done_state().value_or(""), "ok");
}
