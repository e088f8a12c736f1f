// The SCION statechart trace corpus: each X.scxml with its X.json event script; after the initial
// macrostep and after each scripted event, the active atomic states must equal the expected set.
// One gtest per chart (folder_name); virtual time for `after`.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <sstream>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/script.hpp"

using namespace kestrel::hcsm;
namespace fs = std::filesystem;

namespace {

struct ScionCase {
  std::string name;  // folder/stem
  fs::path chart, script;
};

void PrintTo(const ScionCase& c, std::ostream* os) { *os << c.name; }

std::vector<ScionCase> cases() {
  std::vector<ScionCase> out;
  fs::path root = fs::path(KESTREL_SHARED_DATA) / "scxml-scion" / "tests";
  if (!fs::exists(root)) return out;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".scxml") continue;
    fs::path json = e.path();
    json.replace_extension(".json");
    if (!fs::exists(json)) continue;
    ScionCase c;
    c.name = e.path().parent_path().filename().string() + "/" + e.path().stem().string();
    c.chart = e.path();
    c.script = json;
    out.push_back(c);
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return "[" + s + "]";
}

/// Charts whose expectations contradict the W3C algorithm this interpreter follows (reported as
/// skipped and listed in docs/CONFORMANCE.md).
const std::map<std::string, std::string> kKnownFailures = {
    {"more-parallel/test10", "expects an external self-transition inside a <parallel> not to exit it; "
                             "Appendix D's LCCA (compound ancestors only) exits and re-enters the parallel"},
    {"more-parallel/test10b", "same as test10"},
};

class Scion : public ::testing::TestWithParam<ScionCase> {};

}  // namespace

TEST_P(Scion, MatchesExpectedConfigurations) {
  const ScionCase& c = GetParam();
  if (auto k = kKnownFailures.find(c.name); k != kKnownFailures.end()) GTEST_SKIP() << "known deviation: " << k->second;
  std::shared_ptr<const Chart> chart;
  try {
    chart = load_chart(c.chart);
  } catch (const LoadError& e) {
    FAIL() << e.what();
  }
  EventScript script = load_event_script(c.script);
  std::vector<std::vector<std::string>> got;
  RunOptions o;
  o.max_time = Time{0};
  run_script(chart, script, o, [&](const RunStep& s) {
    if (s.step == 0 || s.scripted) got.push_back(s.configuration);
  });
  ASSERT_EQ(got.size(), script.events.size() + 1);
  if (script.initial) {
    EXPECT_EQ(join(got[0]), join(*script.initial)) << "initial configuration";
  }
  for (size_t i = 0; i < script.events.size(); ++i) {
    if (script.events[i].expected) {
      EXPECT_EQ(join(got[i + 1]), join(*script.events[i].expected))
          << "after event " << i << " '" << script.events[i].event.name << "'";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, Scion, ::testing::ValuesIn(cases()), [](const auto& info) {
  std::string n = info.param.name;
  for (char& ch : n)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return n;
});

TEST(ScionCorpus, HasAllCharts) { EXPECT_EQ(cases().size(), 127u); }
