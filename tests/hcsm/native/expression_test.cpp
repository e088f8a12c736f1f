// The native datamodel's expression language, exercised through small charts: arithmetic, types,
// signals, functions, In(), _event fields, scripts and compile-time name resolution.
#include <gtest/gtest.h>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

using namespace kestrel::hcsm;
using namespace std::chrono_literals;

namespace {

/// LoadOptions with these bindings (a designated initialiser would warn about the other fields).
LoadOptions with_bindings(const HostBindings* b) {
  LoadOptions o;
  o.bindings = b;
  return o;
}


/// Evaluates `expr` as the initial value of <data id="r">, with the given extra declarations.
Value eval(const std::string& expr, const HostBindings* b = nullptr, const std::string& decls = "") {
  std::string xml = R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
  <datamodel>)" + decls + R"(<data id="r" expr=")" + expr + R"("/></datamodel><state id="s"/></scxml>)";
  auto chart = load_chart_text(xml, "expr.scxml", with_bindings(b));
  Interpreter it(chart);
  it.start(0s);
  return *it.variable("r");
}

std::string load_error(const std::string& expr, const HostBindings* b = nullptr) {
  std::string xml = "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"kestrel\">\n"
                    "<datamodel><data id=\"x\" expr=\"1\"/></datamodel>\n"
                    "<state id=\"s\"><transition cond=\"" + expr + "\" target=\"s\"/></state></scxml>";
  try {
    load_chart_text(xml, "bad.scxml", with_bindings(b));
  } catch (const LoadError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(HcsmExpression, ArithmeticKeepsIntAndDoubleApart) {
  EXPECT_EQ(eval("7 / 2").as_int(), 3);
  EXPECT_DOUBLE_EQ(eval("7 / 2.0").as_double(), 3.5);
  EXPECT_EQ(eval("7 % 3").as_int(), 1);
  EXPECT_EQ(eval("-(2 + 3) * 4").as_int(), -20);
  EXPECT_DOUBLE_EQ(eval("1.5e1 - 5").as_double(), 10.0);
}

TEST(HcsmExpression, LogicComparisonTernaryAndWords) {
  EXPECT_TRUE(eval("1 &lt; 2 &amp;&amp; !(3 &gt;= 4)").as_bool());
  EXPECT_TRUE(eval("1 &lt; 2 and not false").as_bool());
  EXPECT_EQ(eval("2 == 2.0 ? 'yes' : 'no'").as_string(), "yes");
  EXPECT_TRUE(eval("'abc' == 'abc' or 1 / 0 == 1").as_bool()) << "short-circuit: 1 / 0 is never evaluated";
}

TEST(HcsmExpression, VectorsAndBuiltins) {
  Value v = eval("vec(1, 2, 3) * 2 + vec(0.5, 0, 0)");
  ASSERT_TRUE(v.is_vector());
  EXPECT_DOUBLE_EQ(v.as_vector().v[0], 2.5);
  EXPECT_DOUBLE_EQ(eval("vec(3, 4).y").as_double(), 4.0);
  EXPECT_DOUBLE_EQ(eval("vec(3, 4)[0]").as_double(), 3.0);
  EXPECT_DOUBLE_EQ(eval("sqrt(16) + abs(-1) + clamp(5, 0, 2)").as_double(), 7.0);
  EXPECT_EQ(eval("max(1, 9, 3)").as_int(), 9);
  EXPECT_EQ(eval("str(12) + 'm'").as_string(), "12m");
}

TEST(HcsmExpression, ReadsSignalsAndCallsHostFunctions) {
  double alt = 12.5;
  int64_t sats = 9;
  bool armed = true;
  HostBindings b;
  b.signal("state.alt_m", &alt);
  b.signal("gps.sats", &sats);
  b.signal("armed", &armed);
  b.function("twice", [](std::span<const Value> a) { return Value(a[0].as_double() * 2); });
  EXPECT_DOUBLE_EQ(eval("twice(state.alt_m) + gps.sats", &b).as_double(), 34.0);
  EXPECT_TRUE(eval("armed", &b).as_bool());
}

TEST(HcsmExpression, UnknownNamesAreLoadErrorsWithColumn) {
  std::string e = load_error("x + nope");
  EXPECT_NE(e.find("bad.scxml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown name 'nope'"), std::string::npos) << e;
  EXPECT_NE(load_error("frob(1)").find("unknown function 'frob'"), std::string::npos);
  EXPECT_NE(load_error("In('nowhere')").find("no state 'nowhere'"), std::string::npos);
  EXPECT_NE(load_error("1 +").find("unexpected end"), std::string::npos);
  EXPECT_NE(load_error("(1").find("expected ')'"), std::string::npos);
  EXPECT_NE(load_error("'abc").find("unterminated string"), std::string::npos);
  EXPECT_NE(load_error("_event.bogus").find("unknown event field"), std::string::npos);
}

TEST(HcsmExpression, ScriptsAssignAndEventFieldsAreReadable) {
  auto chart = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
    <datamodel><data id="n" expr="0"/><data id="last" expr="''"/><data id="speed" expr="0.0"/></datamodel>
    <state id="a">
      <transition event="go" target="b"><script>n = n + 1; last = _event.name; speed = _event.data.v</script></transition>
    </state>
    <state id="b"><transition cond="In('b') &amp;&amp; n == 1" target="c"/></state>
    <state id="c"/>
  </scxml>)", "script.scxml");
  Interpreter it(chart);
  it.start(0s);
  it.enqueue({"go", Value(kestrel::hcsm::ValueMap{{"v", Value(3)}})});
  it.step(1s);
  EXPECT_TRUE(it.is_active("c"));
  EXPECT_EQ(it.variable("last")->as_string(), "go");
  EXPECT_DOUBLE_EQ(it.variable("speed")->as_double(), 3.0) << "int assigned to a double variable converts";
}

TEST(HcsmExpression, RuntimeFailuresBecomeErrorExecution) {
  auto chart = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
    <datamodel><data id="n" expr="1"/><data id="s" expr="'text'"/></datamodel>
    <state id="a">
      <onentry><assign location="n" expr="n / 0"/><assign location="s" expr="'never'"/></onentry>
      <transition event="error.execution" target="b"/>
    </state>
    <state id="b"><onentry><assign location="n" expr="'a string'"/></onentry>
      <transition event="error.execution" target="c"/></state>
    <state id="c"/>
  </scxml>)", "err.scxml");
  Interpreter it(chart);
  it.start(0s);
  EXPECT_TRUE(it.is_active("c")) << "division by zero, then a type change of a typed variable";
  EXPECT_EQ(it.variable("s")->as_string(), "text") << "the rest of the failed block is skipped";
  EXPECT_EQ(it.variable("n")->as_int(), 1);
}
