// Declared host bindings (X.bindings.json): the reader's errors name file:line:col; a chart loads
// against the declaration (unknown names and wrong arities are load errors); a scripted run records
// each host call with its arguments in the trace and reads the signals the script sets.
#include <gtest/gtest.h>

#include <sstream>

#include "kestrel/hcsm/declared_bindings.hpp"
#include "kestrel/hcsm/script.hpp"

using namespace kestrel::hcsm;

namespace {

const char* kDecl = R"({
  "host": "test",
  "functions": {"takeoff": ["alt_m"], "hover": [], "status": {"params": [], "returns": 7}},
  "signals": {"state.alt_m": {"type": "double", "value": 0}, "state.on_ground": {"type": "bool", "value": true}},
  "events": ["mode.done", "cmd.*"]
})";

const char* kChart = R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel" initial="ground">
  <datamodel><data id="code" expr="0"/></datamodel>
  <state id="ground">
    <transition event="cmd.takeoff" target="climb"/>
  </state>
  <state id="climb">
    <onentry><script>takeoff(12.5); code = status()</script></onentry>
    <transition event="mode.done" cond="state.alt_m > 12" target="hold"/>
  </state>
  <state id="hold">
    <onentry><script>hover()</script></onentry>
  </state>
</scxml>)";

std::string error_of(const std::string& json) {
  try {
    parse_bindings_decl(json, "b.json");
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(DeclaredBindings, ReadsFunctionsSignalsAndEvents) {
  auto d = parse_bindings_decl(kDecl, "b.json");
  EXPECT_EQ(d.functions.at("takeoff").params.size(), 1u);
  EXPECT_EQ(d.functions.at("status").returns.as_int(), 7);
  EXPECT_EQ(d.signals.at("state.on_ground").type, SignalType::Bool);
  EXPECT_TRUE(d.accepts("cmd.takeoff"));
  EXPECT_TRUE(d.accepts("mode.done"));
  EXPECT_FALSE(d.accepts("mode.failed"));
  EXPECT_FALSE(d.accepts("cmdx"));
}

TEST(DeclaredBindings, ErrorsNameTheLineAndColumn) {
  EXPECT_EQ(error_of("{\n  \"functions\": {\"f\": 3}\n}"), "b.json:2:17: function 'f': expected a list of parameter names");
  EXPECT_EQ(error_of("{\n\"signals\": {\n  \"x\": {\"type\": \"float\"}}}"),
            "b.json:3:3: signal 'x': type 'float' is not double, bool or int");
  EXPECT_EQ(error_of("{\"signal\": {}}"), "b.json:1:2: unknown key 'signal' (expected host, functions, signals, events, comment)");
  EXPECT_NE(error_of("{\"functions\": }").find("b.json:1:15: JSON"), std::string::npos) << error_of("{\"functions\": }");
}

TEST(DeclaredBindings, ChartsLoadAgainstTheDeclaration) {
  ScriptedHost host(parse_bindings_decl(kDecl, "b.json"));
  LoadOptions lo;
  lo.bindings = &host.bindings();
  EXPECT_NO_THROW(load_chart_text(kChart, "c.scxml", lo));
  try {
    load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel" initial="a">
  <state id="a"><onentry><script>takeoff()</script></onentry></state></scxml>)", "c.scxml", lo);
    FAIL() << "a call with the wrong arity loaded";
  } catch (const LoadError& e) {
    EXPECT_NE(std::string(e.what()).find("c.scxml:2:34: in expression 'takeoff()': takeoff() takes 1 argument, not 0"),
              std::string::npos)
        << e.what();
  }
}

TEST(DeclaredBindings, AScriptedRunRecordsCallsAndReadsSignals) {
  ScriptedHost host(parse_bindings_decl(kDecl, "b.json"));
  LoadOptions lo;
  lo.bindings = &host.bindings();
  auto chart = load_chart_text(kChart, "c.scxml", lo);
  auto script = parse_event_script(R"({"events": [
    {"event": {"name": "cmd.takeoff"}},
    {"event": {"name": "mode.done"}, "after": 1000, "signals": {"state.alt_m": 11}},
    {"event": {"name": "mode.done"}, "after": 1000, "signals": {"state.alt_m": 12.5, "state.on_ground": false}}]})",
                                   "s.json");
  std::ostringstream trace;
  JsonlTraceSink sink(trace);
  RunOptions o;
  o.trace = &sink;
  o.host = &host;
  o.max_time = std::chrono::seconds(3);
  run_script(chart, script, o);
  std::string t = trace.str();
  EXPECT_NE(t.find("\"calls\":[\"takeoff(12.5)\",\"status()\"]"), std::string::npos) << t;
  // The first mode.done comes at 11 m: the guard holds; the second at 12.5 m: hover.
  EXPECT_NE(t.find("\"t\":2,\"event\":\"mode.done\",\"cause\":\"external\",\"exited\":[\"climb\"],\"entered\":[\"hold\"]"), std::string::npos) << t;
  EXPECT_NE(t.find("\"calls\":[\"hover()\"]"), std::string::npos) << t;
}

TEST(DeclaredBindings, ScriptsAreHeldToTheDeclaration) {
  ScriptedHost host(parse_bindings_decl(kDecl, "b.json"));
  LoadOptions lo;
  lo.bindings = &host.bindings();
  auto chart = load_chart_text(kChart, "c.scxml", lo);
  RunOptions o;
  o.host = &host;
  auto undeclared = parse_event_script(R"({"events": [{"event": {"name": "mode.failed"}}]})", "s.json");
  EXPECT_THROW(run_script(chart, undeclared, o), LoadError);
  auto bad_signal = parse_event_script(R"({"signals": {"state.alt_m": true}})", "s.json");
  EXPECT_THROW(run_script(chart, bad_signal, o), LoadError);
  auto unknown = parse_event_script(R"({"signals": {"state.nope": 1}})", "s.json");
  EXPECT_THROW(run_script(chart, unknown, o), LoadError);
}
