// Charts under attack (issue 19, items 6-8), each with the real file that showed the problem:
// files outside the chart's folder, devices and oversized files are refused; a chart that invokes
// itself is reported by lint and cut at the invoke depth limit; a backtracking regular expression
// and a 1 GiB string are stopped by the script budget and the ECMAScript heap limit; and loading
// a flat chart of 200,000 states is not quadratic (it took minutes; ctest's TIMEOUT bounds it).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/hcsm/script.hpp"

using namespace kestrel::hcsm;
namespace fs = std::filesystem;

namespace {

const fs::path kDir = fs::path(KESTREL_SOURCE_DIR) / "tests/hcsm/security";

std::string load_error(const fs::path& chart, const LoadOptions& o = {}) {
  try {
    load_chart(chart, o);
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

/// Runs the chart to quiescence; the trace (JSONL) goes to `trace`.
std::unique_ptr<Interpreter> run(const fs::path& chart, std::ostringstream& trace, InterpreterOptions o = {},
                                 const LoadOptions& lo = {}) {
  static std::vector<std::unique_ptr<JsonlTraceSink>> sinks;
  sinks.push_back(std::make_unique<JsonlTraceSink>(trace));
  o.trace = sinks.back().get();
  auto it = std::make_unique<Interpreter>(load_chart(chart, lo), o);
  it->start(Time{0});
  it->step(Time{1000});
  return it;
}

fs::path scratch(const std::string& name) {
  fs::path d = fs::path(KESTREL_BINARY_DIR) / "tests/hcsm/security_scratch" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace

TEST(ChartFiles, DataSrcOutsideTheChartsFolderIsRefusedAtLoad) {
  std::string e = load_error(kDir / "bad_data_passwd.scxml");
  EXPECT_NE(e.find("bad_data_passwd.scxml:5:"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the folders a chart may read"), std::string::npos) << e;
  e = load_error(kDir / "bad_data_dotdot.scxml");
  EXPECT_NE(e.find("outside the folders a chart may read"), std::string::npos) << e;
}

TEST(ChartFiles, AnAllowedRootIsReadable) {
  LoadOptions lo;
  lo.allowed_roots = {"/etc"};
  std::ostringstream trace;
  auto it = run(kDir / "bad_data_passwd.scxml", trace, {}, lo);
  EXPECT_NE(trace.str().find("root:"), std::string::npos) << "the user allowed /etc: the data is read";
}

TEST(ChartFiles, DataInsideTheFolderIsRead) {
  std::ostringstream trace;
  auto it = run(kDir / "data_inside.scxml", trace);
  EXPECT_EQ(it->done_state().value_or(""), "done") << trace.str();
}

TEST(ChartFiles, ADeviceIsNotReadAsAScript) {
  std::string e = load_error(kDir / "bad_script_dev_zero.scxml");
  EXPECT_NE(e.find("bad_script_dev_zero.scxml:4:"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the folders a chart may read"), std::string::npos) << e;
  // Even in an allowed folder a device is not read (it took 2.1 GB and ended in std::bad_alloc).
  LoadOptions lo;
  lo.allowed_roots = {"/dev"};
  e = load_error(kDir / "bad_script_dev_zero.scxml", lo);
  EXPECT_NE(e.find("'/dev/zero' is not a regular file"), std::string::npos) << e;
}

TEST(ChartFiles, ASymbolicLinkOutOfTheFolderIsRefused) {
  fs::path d = scratch("symlink");
  fs::create_symlink("/etc/passwd", d / "innocent.json");
  std::ofstream(d / "chart.scxml") << R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0"
    datamodel="ecmascript" initial="a"><datamodel><data id="x" src="innocent.json"/></datamodel><state id="a"/></scxml>)";
  std::string e = load_error(d / "chart.scxml");
  EXPECT_NE(e.find("outside the folders a chart may read"), std::string::npos) << e;
}

TEST(ChartFiles, FilesOverTheSizeLimitAreRefused) {
  fs::path d = scratch("size");
  std::ofstream(d / "big.js") << std::string(5000, ' ') << "var x = 1;";
  std::ofstream(d / "chart.scxml") << R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0"
    datamodel="ecmascript" initial="a"><script src="big.js"/><state id="a"/></scxml>)";
  LoadOptions lo;
  lo.max_file_bytes = 4096;
  std::string e = load_error(d / "chart.scxml", lo);
  EXPECT_NE(e.find("over the limit of 4096 bytes"), std::string::npos) << e;
  EXPECT_EQ(load_error(d / "chart.scxml"), "") << "within the default limit it loads";
}

TEST(ChartFiles, InvokeSrcexprOutsideTheFolderIsErrorExecution) {
  std::ostringstream trace;
  auto it = run(kDir / "srcexpr_outside.scxml", trace);
  EXPECT_EQ(it->done_state().value_or(""), "refused") << trace.str();
  EXPECT_NE(trace.str().find("outside the folders a chart may read"), std::string::npos) << trace.str();
  EXPECT_EQ(trace.str().find("root:"), std::string::npos) << "nothing of /etc/passwd in the trace";
}

TEST(ChartInvoke, SelfInvocationIsReportedByLint) {
  auto chart = load_chart(kDir / "bad_self_invoke.scxml");
  bool found = false;
  for (const auto& w : chart->lint())
    if (w.error && w.message.find("<invoke> recursion: bad_self_invoke.scxml -> bad_self_invoke.scxml") !=
                       std::string::npos) {
      found = true;
      EXPECT_EQ(w.line, 6);
    }
  EXPECT_TRUE(found);
}

TEST(ChartInvoke, SelfInvocationStopsAtTheDepthLimit) {
  std::ostringstream trace;
  InterpreterOptions o;
  o.max_invoke_depth = 16;
  auto it = run(kDir / "bad_self_invoke.scxml", trace, o);
  EXPECT_NE(trace.str().find("nested 17 deep, over the limit of 16"), std::string::npos) << trace.str().substr(0, 2000);
  // 17 sessions entered state a: the top one and 16 nested; no more.
  size_t entered = 0;
  for (size_t at = trace.str().find("\"entered\":[\"a\"]"); at != std::string::npos;
       at = trace.str().find("\"entered\":[\"a\"]", at + 1))
    ++entered;
  EXPECT_EQ(entered, 17u);
}

TEST(EcmaLimits, BacktrackingRegexIsStoppedByTheBudget) {
  std::ostringstream trace;
  auto it = run(kDir / "regex_backtracking.scxml", trace);
  EXPECT_EQ(it->done_state().value_or(""), "stopped") << trace.str();
  EXPECT_NE(trace.str().find("execution budget of 1000000 operations"), std::string::npos) << trace.str();
}

/// Runs `script` in an ECMAScript chart with `budget`; the final state ("ok" or "stopped") and, when
/// stopped, the error's reason.
std::pair<std::string, std::string> run_regex(const std::string& script, uint64_t budget) {
  auto chart = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="ecmascript" initial="a">
    <datamodel><data id="r" expr="null"/><data id="why" expr="''"/></datamodel>
    <state id="a">
      <onentry><script><![CDATA[)" + script + R"(]]></script></onentry>
      <transition event="error.execution" target="stopped"><assign location="why" expr="_event.data.reason"/></transition>
      <transition cond="r !== null" target="ok"/>
    </state>
    <final id="ok"/><final id="stopped"/></scxml>)", "regex.scxml");
  InterpreterOptions o;
  o.script_budget = budget;
  Interpreter it(chart, o);
  it.start(Time{0});
  return {it.done_state().value_or(""), it.variable("why") ? std::string(it.variable("why")->as_string()) : ""};
}

TEST(EcmaLimits, RegexBacktrackingStepsAreOperationsOfTheBudget) {
  // 16 characters: 2^16 paths, a few ms. Without groups the matcher allocates nothing, so before
  // the backtracking steps counted it was one operation and finished (false) within any budget.
  // Each step counts now, so 20,000 operations stop it deterministically.
  for (const char* re : {"/^(?:a+)+$/", "/(?:a|aa)+$/", "/^(a+)+$/"}) {
    auto [state, why] = run_regex(std::string("r = ") + re + ".test('aaaaaaaaaaaaaaaa!');", 20000);
    EXPECT_EQ(state, "stopped") << re << ": " << why;
    EXPECT_NE(why.find("execution budget of 20000 operations"), std::string::npos) << why;
  }
  // The same expression on input it matches at once runs within that budget, and gives its answer.
  auto [ok, none] = run_regex("r = /^(a+)+$/.test('aaaaaaaaaaaaaaaa') && !/^(a+)+$/.test('b');", 20000);
  EXPECT_EQ(ok, "ok") << none;
  // So do ordinary expressions over a longer text: split, replace with groups, global match.
  auto [ok2, none2] = run_regex(
      "var s = new Array(200).join('lat=58.39,lon=15.57;'); "
      "r = s.split(';').length === 200 && s.replace(/lat=([0-9.]+)/g, '$1').indexOf('lat') < 0 && "
      "s.match(/lon=[0-9.]+/g).length === 199;", 20000);
  EXPECT_EQ(ok2, "ok") << none2;
}

class CatastrophicRegex : public ::testing::TestWithParam<const char*> {};

TEST_P(CatastrophicRegex, IsStoppedByTheDefaultBudgetAtOnce) {
  // The probe of issue 19 and its relatives on 40 characters: 2^40 paths. Before, those without a
  // group ran until Duktape's own limit of 1e9 steps, 14-19 s ("RangeError: regexp step limit",
  // measured on the project machine); those with groups were stopped by the allocation count. The
  // default budget of 1e6 operations ends all of them in milliseconds. The wall bound is generous
  // (a loaded 2-core machine): the error's reason is what is asserted.
  const std::string re = GetParam();
  const char c = re.find('x') != std::string::npos ? 'x' : 'a';
  const auto t0 = std::chrono::steady_clock::now();
  auto [state, why] = run_regex("r = " + re + ".test('" + std::string(40, c) + "!');", 1'000'000);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(state, "stopped") << why;
  EXPECT_NE(why.find("execution budget of 1000000 operations"), std::string::npos) << why;
  EXPECT_LT(s, 5.0) << re;
}

INSTANTIATE_TEST_SUITE_P(Issue19, CatastrophicRegex,
                         ::testing::Values("/^(a+)+$/", "/^(?:a+)+$/", "/(a|aa)+$/", "/(?:a|aa)+$/", "/(x+x+)+y/",
                                           "/(?:x+x+)+y/"));

TEST(EcmaLimits, AGibibyteStringHitsTheHeapLimit) {
  std::ostringstream trace;
  auto it = run(kDir / "huge_string.scxml", trace);
  EXPECT_EQ(it->done_state().value_or(""), "stopped") << trace.str();
  EXPECT_NE(trace.str().find("ECMAScript heap limit of 67108864 bytes reached"), std::string::npos) << trace.str();
}

TEST(EcmaLimits, TheHeapStaysUsableAfterTheLimit) {
  // After a refused allocation the same session evaluates again (the limit is per evaluation).
  std::ostringstream trace;
  InterpreterOptions o;
  auto chart = load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="ecmascript" initial="a">
    <datamodel><data id="n" expr="0"/></datamodel>
    <state id="a">
      <onentry><script>n = 'x'.repeat(Math.pow(2, 29)).length;</script></onentry>
      <transition event="error.execution" target="b"/>
    </state>
    <state id="b">
      <onentry><script>n = 'y'.repeat(1000).length;</script></onentry>
      <transition cond="n === 1000" target="done"/>
    </state>
    <final id="done"/></scxml>)", "heap_again.scxml");
  Interpreter it(chart, o);
  it.start(Time{0});
  EXPECT_EQ(it.done_state().value_or(""), "done");
}

TEST(ChartScale, AFlatChartOf200kStatesLoadsAndLintsInLinearTime) {
  fs::path d = scratch("flat");
  {
    std::ofstream f(d / "flat_200k.scxml");
    f << "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"null\" initial=\"s0\">\n";
    const int n = 200000;
    for (int i = 0; i < n; ++i)
      f << "  <state id=\"s" << i << "\"><transition event=\"e\" target=\"s" << (i + 1) % n << "\"/></state>\n";
    f << "</scxml>\n";
  }
  auto chart = load_chart(d / "flat_200k.scxml");
  EXPECT_EQ(chart->state_ids().size(), 200000u);
  EXPECT_TRUE(chart->lint().empty());
}

// Charts that keep the interpreter busy at one virtual instant (issue 19; found by
// hcsm_loader_fuzzer in the 620 s campaign of 2026-12-25): the per-step() limits bound each call,
// not the run, so `hcsm run --max-time 1` never ended. The work of one instant is now bounded
// (InterpreterOptions::instant_microstep_limit): the interpreter halts and says where.
namespace {

std::shared_ptr<const Chart> text_chart(const std::string& body) {
  return load_chart_text(R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="kestrel">)" + body +
                             "</scxml>",
                         "busy.scxml");
}

}  // namespace

TEST(BusyCharts, TheFuzzersChartHaltsNamingItsStateAndEvent) {
  // A parallel state with an eventless way out to `out`, whose eventless way back (through a deep
  // history) closes the cycle; `out` sends itself an event on every entry. The original input, kept
  // as the fuzzer wrote it (two attributes garbled, which is what makes both transitions eventless).
  RunOptions o;
  o.max_time = std::chrono::seconds(1);
  const RunResult r = run_script(load_chart(kDir / "busy_livelock_resend.scxml"), {}, o);
  EXPECT_FALSE(r.finished);
  EXPECT_NE(r.halted.find("1000000 microsteps at t=0.000 s without virtual time advancing"), std::string::npos) << r.halted;
  EXPECT_NE(r.halted.find("state(s) [out], event 'baco'"), std::string::npos) << r.halted;
  EXPECT_EQ(r.t, Time{0});
}

TEST(BusyCharts, ASelfSendingLoopHaltsAndLaterStepsDoNothing) {
  InterpreterOptions o;
  o.instant_microstep_limit = 5000;
  Interpreter it(text_chart(R"(<state id="a"><onentry><send event="tick"/></onentry><transition event="tick" target="a"/></state>)"), o);
  it.start(Time{0});
  for (int k = 0; k < 10 && it.halted().empty(); ++k) it.step(Time{0});
  ASSERT_FALSE(it.halted().empty());
  EXPECT_NE(it.halted().find("5000 microsteps at t=0.000 s"), std::string::npos) << it.halted();
  EXPECT_NE(it.halted().find("[a], event 'tick'"), std::string::npos) << it.halted();
  EXPECT_FALSE(it.busy());
  it.enqueue({"tick", {}});
  it.step(std::chrono::seconds(5));  // halted: time passing does not restart it
  EXPECT_FALSE(it.halted().empty());
}

TEST(BusyCharts, MuchWorkAtOneInstantThatEndsIsNotHalted) {
  // 150,000 self-sent events at t = 0 (more than one step()'s macrostep budget, 100,000): the run goes
  // on at the same instant until the chart finishes, instead of ending with events still queued.
  RunOptions o;
  const RunResult r = run_script(text_chart(R"(<datamodel><data id="n" expr="0"/></datamodel>
      <state id="a"><onentry><assign location="n" expr="n + 1"/><send event="tick"/></onentry>
        <transition event="tick" cond="n &lt; 150000" target="a"/><transition event="tick" target="done"/></state>
      <final id="done"/>)"),
                                 {}, o);
  EXPECT_TRUE(r.finished);
  EXPECT_TRUE(r.halted.empty()) << r.halted;
}

TEST(BusyCharts, AnEventQueueAndTheDelayedSendsAreBounded) {
  std::ostringstream trace;
  JsonlTraceSink sink(trace);
  InterpreterOptions o;
  o.trace = &sink;
  o.instant_microstep_limit = 400'000;
  // Every event sends two: the queue grows by one per macrostep until it is full.
  Interpreter it(text_chart(R"(<state id="a"><onentry><send event="t"/></onentry>
      <transition event="t"><send event="t"/><send event="t"/></transition></state>)"),
                 o);
  it.start(Time{0});
  for (int k = 0; k < 40 && it.halted().empty(); ++k) it.step(Time{0});
  EXPECT_NE(trace.str().find("its event queue is full (100000 events)"), std::string::npos);
  EXPECT_FALSE(it.halted().empty());

  std::ostringstream trace2;
  JsonlTraceSink sink2(trace2);
  o.trace = &sink2;
  Interpreter later(text_chart(R"(<state id="a"><onentry><send event="later" delay="10s"/><send event="again"/></onentry>
      <transition event="again" target="a"/></state>)"),
                    o);
  later.start(Time{0});
  for (int k = 0; k < 40 && later.halted().empty(); ++k) later.step(Time{0});
  EXPECT_NE(trace2.str().find("too many delayed sends pending (100000)"), std::string::npos);
}

