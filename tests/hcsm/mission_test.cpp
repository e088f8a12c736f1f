// Scenario test: the skeleton mission chart on the native datamodel, stepped in virtual time with host
// functions that record which control mode was started and a signal for the altitude estimate.
#include <gtest/gtest.h>

#include <sstream>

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


struct Vehicle {
  double alt_m = 0;
  bool on_ground = true;
  std::vector<std::string> modes;
  HostBindings bindings() {
    HostBindings b;
    b.signal("state.alt_m", &alt_m);
    b.signal("state.on_ground", &on_ground);
    auto mode = [this](std::string name) {
      return [this, name](std::span<const Value> args) {
        std::string m = name;
        for (const auto& a : args) m += " " + a.to_display();
        modes.push_back(m);
        return Value(true);
      };
    };
    b.function("mode_takeoff", mode("takeoff"));
    b.function("mode_goto", mode("goto"));
    b.function("mode_scan", mode("scan"));
    b.function("mode_land", mode("land"));
    b.function("mode_hover", mode("hover"));
    return b;
  }
};

std::string fixture() { return std::string(KESTREL_SOURCE_DIR) + "/tests/hcsm/fixtures/mission.scxml"; }

}  // namespace

TEST(HcsmMission, FliesTheWholeMissionInVirtualTime) {
  Vehicle v;
  HostBindings b = v.bindings();
  auto chart = load_chart(fixture(), with_bindings(&b));
  std::ostringstream trace;
  JsonlTraceSink sink(trace);
  Interpreter it(chart, {&sink});
  it.start(0s);
  EXPECT_EQ(it.configuration(), std::vector<std::string>{"takeoff"});
  ASSERT_EQ(v.modes, std::vector<std::string>{"takeoff 30"});
  EXPECT_EQ(it.next_timer(), std::optional<Time>(600s));

  // Guard reads the live signal: too low, the transition does not fire.
  v.alt_m = 10;
  it.enqueue({"mode.done", {}});
  it.step(5s);
  EXPECT_TRUE(it.is_active("takeoff"));
  v.alt_m = 29.5;
  it.enqueue({"mode.done", {}});
  it.step(20s);
  EXPECT_TRUE(it.is_active("transit"));
  EXPECT_EQ(it.variable("legs")->as_int(), 1);
  for (const char* expect : {"scan", "return", "land"}) {
    it.enqueue({"mode.done", {}});
    it.step(30s);
    EXPECT_TRUE(it.is_active(expect)) << expect;
  }
  EXPECT_EQ(it.variable("reason")->as_string(), "short");
  v.on_ground = true;
  it.enqueue({"mode.done", {}});
  it.step(40s);
  EXPECT_TRUE(it.finished());
  EXPECT_EQ(it.done_state(), std::optional<std::string>("landed"));
  EXPECT_EQ(it.next_timer(), std::nullopt) << "leaving `mission` cancels the timeout";
  EXPECT_EQ(v.modes, (std::vector<std::string>{"takeoff 30", "goto 1", "scan", "goto 0", "land"}));
  // Trace: one line per macrostep, starting with the initial one.
  std::string t = trace.str();
  EXPECT_EQ(t.substr(0, t.find('\n')),
            R"({"t":0,"event":null,"cause":"start","exited":[],"entered":["mission","takeoff"],)"
            R"("configuration":["takeoff"],"sends":["mission.timeout"],"logs":["mission: start at 30"]})");
}

TEST(HcsmMission, TimeoutFiresInInjectedTimeAndReturns) {
  Vehicle v;
  HostBindings b = v.bindings();
  auto chart = load_chart(fixture(), with_bindings(&b));
  Interpreter it(chart);
  it.start(0s);
  it.step(599s);
  EXPECT_TRUE(it.is_active("takeoff"));
  it.step(600s);
  EXPECT_TRUE(it.is_active("return"));
  EXPECT_EQ(it.variable("reason")->as_string(), "timeout");
}

TEST(HcsmMission, FailureGoesToHoverOutsideTheNestedStates) {
  Vehicle v;
  HostBindings b = v.bindings();
  auto chart = load_chart(fixture(), with_bindings(&b));
  Interpreter it(chart);
  it.start(0s);
  it.enqueue({"mode.failed", {}});
  it.step(1s);
  EXPECT_EQ(it.configuration(), std::vector<std::string>{"hover"});
  EXPECT_EQ(v.modes.back(), "hover");
  // Re-entering `mission` (external transition to hover exits and re-enters it) restarts the timer.
  EXPECT_EQ(it.next_timer(), std::optional<Time>(601s));
}

TEST(HcsmMission, UnknownHostNameIsALoadErrorWithPosition) {
  HostBindings none;
  try {
    load_chart(fixture(), with_bindings(&none));
    FAIL() << "expected a LoadError";
  } catch (const LoadError& e) {
    EXPECT_EQ(e.line, 23);
    EXPECT_NE(std::string(e.what()).find("mission.scxml:23:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("unknown function 'mode_takeoff'"), std::string::npos) << e.what();
  }
}
