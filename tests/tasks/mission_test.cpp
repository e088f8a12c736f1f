// Scenario: the push-button mission in simulated time, with the real chart from tasks/charts.
#include "kestrel/tasks/mission.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "kestrel/tasks/mission_report.hpp"
#include "fly_mission.hpp"

using kestrel::tasks::MissionConfig;
using kestrel::tasks::MissionResult;

namespace {

MissionConfig default_config() { return kestrel::tasks::testing::shipped_chart_config(); }
using kestrel::tasks::testing::fly;

}  // namespace

TEST(PushButtonMission, VisitsModesInOrderAndLandsAtHome) {
  auto r = fly(default_config());
  ASSERT_TRUE(r.finished);
  EXPECT_TRUE(r.landed);
  const std::vector<std::string> expected{"takeoff", "transit", "scan", "return", "land"};
  std::vector<std::string> modes;
  for (const auto& m : r.modes_visited)
    if (std::find(expected.begin(), expected.end(), m) != expected.end()) modes.push_back(m);
  EXPECT_EQ(modes, expected);
  EXPECT_EQ(r.modes_visited.back(), "landed");
  EXPECT_EQ(std::count(r.modes_visited.begin(), r.modes_visited.end(), "failsafe"), 0);
  EXPECT_LT(r.landing_error_m, 0.5);
  EXPECT_GT(r.coverage, 0.98);
  EXPECT_GT(r.flight_time_s, 60);
  EXPECT_EQ(r.telemetry.back().position.alt_m, 0.0);
}

TEST(PushButtonMission, ScansAtTheRequestedAltitude) {
  auto c = default_config();
  c.alt_m = 45;
  auto r = fly(c);
  ASSERT_TRUE(r.finished);
  double max_dev = 0;
  for (const auto& s : r.telemetry)
    if (s.mode == "scan") max_dev = std::max(max_dev, std::abs(s.position.alt_m - 45));
  EXPECT_LT(max_dev, 0.5);
}

TEST(PushButtonMission, SameInputsGiveByteIdenticalTraceAndTelemetry) {
  std::string t1, t2;
  auto r1 = fly(default_config(), &t1);
  auto r2 = fly(default_config(), &t2);
  EXPECT_FALSE(t1.empty());
  EXPECT_EQ(t1, t2);
  auto dir = std::filesystem::temp_directory_path();
  kestrel::tasks::write_telemetry_csv(r1, dir / "kestrel_tel1.csv");
  kestrel::tasks::write_telemetry_csv(r2, dir / "kestrel_tel2.csv");
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  EXPECT_EQ(slurp(dir / "kestrel_tel1.csv"), slurp(dir / "kestrel_tel2.csv"));
}

TEST(PushButtonMission, TraceRecordsCarryTheContractFields) {
  std::string trace;
  fly(default_config(), &trace);
  std::istringstream in(trace);
  std::string first;
  std::getline(in, first);
  for (const char* key : {"\"t\":", "\"event\":", "\"exited\":", "\"entered\":", "\"configuration\":"})
    EXPECT_NE(first.find(key), std::string::npos) << key << " missing in " << first;
}

TEST(PushButtonMission, ABrokenChartIsALoadError) {
  auto c = default_config();
  auto bad = std::filesystem::temp_directory_path() / "kestrel_bad_mission.scxml";
  std::ofstream(bad) << "<scxml xmlns=\"http://www.w3.org/2005/07/scxml\" version=\"1.0\" datamodel=\"kestrel\">\n"
                        "  <state id=\"a\"><transition target=\"nowhere\"/></state>\n</scxml>\n";
  c.chart = bad;
  EXPECT_THROW(fly(c), kestrel::hcsm::LoadError);
}

// Execution monitoring on the real mission: the standard rules hold on the default mission; a rule
// broken while climbing through 20 m is reported once, at the time the vehicle passes 20 m, and the
// chart receives it as an event (the trace); summary.json lists the rules and the violations.
TEST(PushButtonMission, StandardMonitorsHoldAndAViolationIsReportedWhenItHappens) {
  auto c = default_config();
  auto r = fly(c);
  EXPECT_EQ(c.monitors.size(), 4u);
  EXPECT_TRUE(r.violations.empty());
  c.monitors.push_back({"below_20", "always state.alt_m < 20"});
  std::string trace;
  r = fly(c, &trace);
  ASSERT_TRUE(r.finished && r.landed);  // the mission chart ignores the event
  ASSERT_EQ(r.violations.size(), 1u);
  EXPECT_EQ(r.violations[0].rule, "below_20");
  double first = NAN;
  for (const auto& s : r.telemetry)
    if (s.position.alt_m >= 20) {
      first = s.t_s;
      break;
    }
  EXPECT_NEAR(r.violations[0].t_s, first, 0.5);  // telemetry is the truth at 10 Hz, the rule sees the estimate
  EXPECT_NE(trace.find("\"event\":\"monitor.below_20\""), std::string::npos);
  auto file = std::filesystem::temp_directory_path() / "kestrel_monitor_summary.json";
  kestrel::tasks::write_summary_json(r, c, file);
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_NE(text.find("\"rule\": \"below_20\""), std::string::npos);
  EXPECT_NE(text.find("\"monitor_violations\""), std::string::npos);
}
