// Golden trace tests of tests/hcsm/golden (the same check `kestrel hcsm test` runs), plus the
// runner's own behaviour: a changed chart is reported with the first differing step.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "kestrel/hcsm/golden.hpp"

using namespace kestrel::hcsm;
namespace fs = std::filesystem;

TEST(HcsmGolden, FixturesMatchTheirTraces) {
  auto cases = run_golden_dir(fs::path(KESTREL_SOURCE_DIR) / "tests/hcsm/golden", false);
  ASSERT_GE(cases.size(), 3u);
  for (const auto& c : cases) EXPECT_TRUE(c.passed) << c.name << "\n" << c.report;
}

TEST(HcsmGolden, ReportsTheFirstDifferingStepAndUpdateRewrites) {
  fs::path dir = fs::path(KESTREL_BINARY_DIR) / "hcsm_golden_tmp";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; };
  const std::string head = R"(<scxml xmlns="http://www.w3.org/2005/07/scxml" version="1.0" datamodel="null">)";
  write("c.scxml", head + R"(<state id="a"><transition event="go" target="b"/></state><state id="b"/></scxml>)");
  write("c.events.json", R"({"events":[{"event":{"name":"go"},"after":5}]})");
  auto first = run_golden_dir(dir, false);
  ASSERT_EQ(first.size(), 1u);
  EXPECT_FALSE(first[0].passed);
  EXPECT_NE(first[0].report.find("--update"), std::string::npos);
  EXPECT_TRUE(run_golden_dir(dir, true)[0].updated);
  EXPECT_TRUE(run_golden_dir(dir, false)[0].passed);
  write("c.scxml", head + R"(<state id="a"><transition event="go" target="c"/></state><state id="b"/><state id="c"/></scxml>)");
  auto changed = run_golden_dir(dir, false);
  EXPECT_FALSE(changed[0].passed);
  EXPECT_NE(changed[0].report.find("step 1 differs"), std::string::npos) << changed[0].report;
  EXPECT_NE(changed[0].report.find("~ configuration: expected [\"b\"], got [\"c\"]"), std::string::npos)
      << changed[0].report;
  write("c.scxml", "<scxml");
  EXPECT_TRUE(run_golden_dir(dir, false)[0].invalid);
  fs::remove_all(dir);
}
