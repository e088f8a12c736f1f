// Resuming a mission that returned early: how far along its path a run got, what is left, the
// resume.json round trip, and a battery-low return followed by a resume that together cover the area.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "kestrel/core/input_error.hpp"
#include "kestrel/tasks/resume.hpp"
#include "fly_mission.hpp"

using namespace kestrel::tasks;

namespace {
MissionConfig config() { return kestrel::tasks::testing::shipped_chart_config(); }
using kestrel::tasks::testing::fly;
std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("kestrel_resume_" + std::to_string(::getpid()) + "_" + name);
}
}  // namespace

TEST(Resume, ProgressFollowsThePathForwardOnly) {
  const std::vector<Eigen::Vector2d> path{{0, 0}, {100, 0}, {100, 20}, {0, 20}};
  EXPECT_EQ(progress_along(path, {}).segment, 0u);
  auto p = progress_along(path, {{10, 1}, {50, -1}, {100, 5}, {80, 21}});
  EXPECT_EQ(p.segment, 2u);
  EXPECT_NEAR(p.fraction, 0.2, 1e-9);
  // A sample back on the first line (nearer to it than to the third) does not move progress back,
  // and one far from the path is ignored.
  auto q = progress_along(path, {{10, 1}, {50, -1}, {100, 5}, {80, 21}, {60, 2}, {500, 500}});
  EXPECT_EQ(q.segment, 2u);
  EXPECT_NEAR(q.fraction, 0.2, 1e-9);
}

TEST(Resume, WhatIsLeftStartsALittleBeforeWhereScanningStopped) {
  ResumeState s;
  s.path_enu_m = {{0, 0, 30}, {100, 0, 30}, {100, 20, 30}, {0, 20, 30}};
  s.progress = {1, 0.5};  // 10 m up the turn leg
  auto left = path_left(s, 5.0);
  ASSERT_EQ(left.size(), 3u);
  EXPECT_TRUE(left[0].isApprox(Eigen::Vector3d(100, 5, 30)));
  EXPECT_TRUE(left[1].isApprox(Eigen::Vector3d(100, 20, 30)));
  // Backing up past a corner continues on the previous segment.
  s.progress = {1, 0.1};  // 2 m up the turn leg
  left = path_left(s, 5.0);
  ASSERT_EQ(left.size(), 4u);
  EXPECT_TRUE(left[0].isApprox(Eigen::Vector3d(97, 0, 30)));
  EXPECT_TRUE(left[1].isApprox(Eigen::Vector3d(100, 0, 30)));
  s.complete = true;
  EXPECT_TRUE(path_left(s).empty());
  EXPECT_THROW(resume_config(s, "resume.json"), kestrel::core::InputError);
}

TEST(Resume, ABatteryLowReturnThenAResumeCoverTheAreaTogether) {
  auto c = config();
  c.faults.push_back(kestrel::kernel::sim::parse_fault("battery:24@90"));
  c.rally_en_m = {{500, 500}};  // kept through resume.json (too far to be chosen)
  const MissionResult first = fly(c);
  ASSERT_TRUE(first.finished && first.landed);
  ASSERT_FALSE(first.outcome.empty());
  EXPECT_LT(first.coverage, 0.8);
  const ResumeState s1 = resume_state(c, first, nullptr);
  EXPECT_FALSE(s1.complete);
  EXPECT_GT(s1.progress.segment, 0u);
  // Through the file, as `--resume RUN_DIR` reads it.
  const auto file = temp_file("resume.json");
  write_resume_json(s1, file);
  const ResumeState read = read_resume_json(file);
  EXPECT_EQ(read.progress.segment, s1.progress.segment);
  EXPECT_EQ(read.path_enu_m.size(), s1.path_enu_m.size());
  EXPECT_EQ(read.mission.area.vertices.size(), c.area.vertices.size());
  EXPECT_EQ(read.mission.rally_en_m.size(), 1u);
  EXPECT_EQ(read.scanned_en.size(), 1u);
  MissionConfig again = resume_config(read, file.string());
  EXPECT_TRUE(again.faults.empty());  // a fresh battery
  // Only what is left: shorter than the whole path.
  double whole = 0, left = 0;
  for (std::size_t i = 1; i < s1.path_enu_m.size(); ++i) whole += (s1.path_enu_m[i] - s1.path_enu_m[i - 1]).norm();
  for (std::size_t i = 1; i < again.path_enu_m.size(); ++i) left += (again.path_enu_m[i] - again.path_enu_m[i - 1]).norm();
  double scanned = 0;
  for (std::size_t i = 1; i < s1.scanned_en[0].size(); ++i) scanned += (s1.scanned_en[0][i] - s1.scanned_en[0][i - 1]).norm();
  EXPECT_GT(scanned, 300.0);
  EXPECT_NEAR(whole - left, scanned, 25.0);  // what is left = the path less what was scanned (and 5 m back)
  again.chart = config().chart;  // resume.json does not say which chart flies it
  const MissionResult second = fly(again);
  ASSERT_TRUE(second.finished && second.landed);
  EXPECT_TRUE(second.outcome.empty()) << second.outcome;
  EXPECT_LT(second.coverage, 0.9);       // this run alone saw what was left
  EXPECT_GE(second.coverage_all_runs, 0.999);  // both together: the whole area
  const ResumeState s2 = resume_state(again, second, &read);
  EXPECT_TRUE(s2.complete);
  EXPECT_EQ(s2.runs, 2);
  EXPECT_TRUE(path_left(s2).empty());
  std::filesystem::remove(file);
}

TEST(Resume, ABadResumeFileNamesTheKey) {
  const auto file = temp_file("bad.json");
  auto message = [&](const std::string& text) {
    std::ofstream(file) << text;
    try {
      read_resume_json(file);
    } catch (const kestrel::core::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("invalid JSON"), std::string::npos);
  EXPECT_NE(message(R"({"version": 2})").find("\"version\": expected 1"), std::string::npos);
  EXPECT_NE(message(R"({"version": 1, "runs": 1, "complete": false, "home": [58.4]})").find("\"home\""), std::string::npos);
  EXPECT_THROW(read_resume_json(file.string() + ".missing"), kestrel::core::InputError);
  std::filesystem::remove(file);
}
