// Interpreter semantics on small charts: parallel states, history, done events, internal vs external
// transitions, delayed sends and cancel, invoke, the microstep limit, thread-safe enqueue.
#include <gtest/gtest.h>

#include <sstream>
#include <thread>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

using namespace kestrel::hcsm;
using namespace std::chrono_literals;

namespace {

std::shared_ptr<const Chart> chart(const std::string& body, const std::string& dm = "kestrel") {
  return load_chart_text("<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"" + dm +
                             "\">" + body + "</scxml>",
                         "test.scxml");
}

using Ids = std::vector<std::string>;

}  // namespace

TEST(HcsmInterpreter, ParallelRegionsAndDoneStateOfParallel) {
  auto c = chart(R"(<parallel id="p">
      <state id="r1"><state id="a"><transition event="e" target="af"/></state><final id="af"/></state>
      <state id="r2"><state id="b"><transition event="f" target="bf"/></state><final id="bf"/></state>
      <transition event="done.state.p" target="end"/>
    </parallel><final id="end"/>)");
  Interpreter it(c);
  it.start(0s);
  EXPECT_EQ(it.configuration(), (Ids{"a", "b"}));
  it.enqueue({"e", {}});
  it.step(1s);
  EXPECT_EQ(it.configuration(), (Ids{"af", "b"}));
  it.enqueue({"f", {}});
  it.step(2s);
  EXPECT_TRUE(it.finished());
  EXPECT_EQ(it.done_state(), std::optional<std::string>("end"));
}

TEST(HcsmInterpreter, ShallowAndDeepHistoryRestoreTheConfiguration) {
  auto c = chart(R"(<state id="top">
      <history id="hs"><transition target="x"/></history>
      <history id="hd" type="deep"><transition target="x"/></history>
      <state id="x"><transition event="next" target="y"/></state>
      <state id="y"><state id="y1"><transition event="next" target="y2"/></state><state id="y2"/></state>
      <transition event="out" target="away"/>
    </state>
    <state id="away"><transition event="back.shallow" target="hs"/><transition event="back.deep" target="hd"/></state>)");
  Interpreter it(c);
  it.start(0s);
  for (const char* e : {"next", "next", "out", "back.deep"}) it.enqueue({e, {}});
  it.step(1s);
  EXPECT_EQ(it.configuration(), Ids{"y2"});
  for (const char* e : {"out", "back.shallow"}) it.enqueue({e, {}});
  it.step(2s);
  EXPECT_EQ(it.configuration(), Ids{"y1"}) << "shallow history re-enters y by its default";
}

TEST(HcsmInterpreter, InternalTransitionDoesNotExitItsSource) {
  auto c = chart(R"(<datamodel><data id="exits" expr="0"/></datamodel>
    <state id="s"><onexit><assign location="exits" expr="exits + 1"/></onexit>
      <transition event="int" type="internal" target="s2"/><transition event="ext" target="s2"/>
      <state id="s1"/><state id="s2"/></state>)");
  Interpreter it(c);
  it.start(0s);
  it.enqueue({"int", {}});
  it.step(1s);
  EXPECT_EQ(it.variable("exits")->as_int(), 0);
  it.enqueue({"ext", {}});
  it.step(2s);
  EXPECT_EQ(it.variable("exits")->as_int(), 1);
}

TEST(HcsmInterpreter, EventDescriptorsMatchByTokenPrefix) {
  auto c = chart(R"(<state id="a"><transition event="mode.* other" target="b"/></state>
    <state id="b"><transition event="*" target="c"/></state><state id="c"/>)");
  Interpreter it(c);
  it.start(0s);
  it.enqueue({"modex", {}});
  it.step(1s);
  EXPECT_TRUE(it.is_active("a")) << "'mode' does not match 'modex'";
  it.enqueue({"mode.done.ok", {}});
  it.step(2s);
  EXPECT_TRUE(it.is_active("b"));
  it.enqueue({"anything", {}});
  it.step(3s);
  EXPECT_TRUE(it.is_active("c"));
}

TEST(HcsmInterpreter, DelayedSendsFireInOrderAtTheirDueTimeAndCancelStopsThem) {
  std::ostringstream trace;
  JsonlTraceSink sink(trace);
  auto c = chart(R"(<state id="a">
      <onentry><send event="t2" delay="2s"/><send event="t1" delay="1s"/><send id="k" event="t3" delay="3s"/></onentry>
      <transition event="t1" target="b"/></state>
    <state id="b"><onentry><cancel sendid="k"/></onentry><transition event="t2" target="c"/><transition event="t3" target="a"/></state>
    <state id="c"/>)");
  Interpreter it(c, {&sink});
  it.start(0s);
  EXPECT_EQ(it.next_timer(), std::optional<Time>(1s));
  it.step(10s);
  EXPECT_TRUE(it.is_active("c"));
  EXPECT_EQ(it.next_timer(), std::nullopt);
  EXPECT_NE(trace.str().find(R"({"t":1,"event":"t1","cause":"timer")"), std::string::npos) << trace.str();
  EXPECT_NE(trace.str().find(R"({"t":2,"event":"t2","cause":"timer")"), std::string::npos) << trace.str();
}

TEST(HcsmInterpreter, MicrostepLimitTurnsALivelockIntoErrorExecution) {
  std::ostringstream trace;
  JsonlTraceSink sink(trace);
  auto c = chart(R"(<state id="a"><onentry><raise event="loop"/></onentry>
      <transition event="loop" target="a"/><transition event="error.execution" target="stuck"/></state>
    <state id="stuck"/>)");
  Interpreter it(c, {&sink, 50});
  it.start(0s);
  it.step(1s);
  EXPECT_TRUE(it.is_active("stuck"));
  EXPECT_NE(trace.str().find("microstep limit (50) reached"), std::string::npos);
}

TEST(HcsmInterpreter, InvokedChildTalksToItsParentAndFinishes) {
  auto c = chart(R"(<state id="outer">
      <invoke id="kid"><content><scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
        <state id="k"><onentry><send target="#_parent" event="hello"/></onentry><transition event="bye" target="kf"/></state>
        <final id="kf"/></scxml></content></invoke>
      <state id="wait"><transition event="hello" target="talk"/></state>
      <state id="talk"><onentry><send target="#_kid" event="bye"/></onentry>
        <transition event="done.invoke.kid" target="ok"/></state>
    </state>
    <state id="ok"/>)");
  Interpreter it(c);
  it.start(0s);
  EXPECT_TRUE(it.is_active("ok"));
}

TEST(HcsmInterpreter, LeavingTheInvokingStateCancelsTheChild) {
  auto c = chart(R"(<state id="a">
      <invoke id="kid"><content><scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">
        <state id="k"><onentry><send target="#_parent" event="late" delay="1s"/></onentry></state></scxml></content></invoke>
      <transition event="leave" target="b"/></state>
    <state id="b"><transition event="late" target="wrong"/></state><state id="wrong"/>)");
  Interpreter it(c);
  it.start(0s);
  EXPECT_EQ(it.next_timer(), std::optional<Time>(1s));
  it.enqueue({"leave", {}});
  it.step(0s);
  EXPECT_EQ(it.next_timer(), std::nullopt) << "the child's pending send died with it";
  it.step(2s);
  EXPECT_TRUE(it.is_active("b"));
}

TEST(HcsmInterpreter, OneChartManyInterpretersAndThreadSafeEnqueue) {
  auto c = chart(R"(<datamodel><data id="n" expr="0"/></datamodel>
    <state id="s"><transition event="tick"><assign location="n" expr="n + 1"/></transition></state>)");
  Interpreter a(c), b(c);
  a.start(0s);
  b.start(0s);
  std::vector<std::thread> producers;
  for (int t = 0; t < 4; ++t)
    producers.emplace_back([&] {
      for (int i = 0; i < 250; ++i) a.enqueue({"tick", {}});
    });
  for (auto& p : producers) p.join();
  a.step(1s);
  b.step(1s);
  EXPECT_EQ(a.variable("n")->as_int(), 1000);
  EXPECT_EQ(b.variable("n")->as_int(), 0);
}

TEST(HcsmInterpreter, SameInputsGiveByteIdenticalTraces) {
  auto c = chart(R"(<datamodel><data id="n" expr="0"/></datamodel>
    <parallel id="p"><state id="x"><transition event="e" target="x"><assign location="n" expr="n + 1"/><send event="later" delay="250ms"/></transition></state>
    <state id="y"><transition event="later"><log label="n" expr="n"/></transition></state></parallel>)");
  auto run = [&] {
    std::ostringstream out;
    JsonlTraceSink sink(out);
    Interpreter it(c, {&sink});
    it.start(0s);
    for (int i = 0; i < 5; ++i) {
      it.enqueue({"e", {}});
      it.step(Time(i * 100'000));
    }
    it.step(5s);
    return out.str();
  };
  std::string first = run();
  EXPECT_EQ(first, run());
  EXPECT_NE(first.find(R"("t":0.25,"event":"later")"), std::string::npos) << first;
}
