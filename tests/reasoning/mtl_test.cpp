#include "kestrel/reasoning/mtl.hpp"

#include <gtest/gtest.h>

#include <vector>

using kestrel::reasoning::MtlFormula;
using kestrel::reasoning::MtlMonitor;
using kestrel::reasoning::MtlParseError;
using kestrel::reasoning::MtlRuleSet;
using kestrel::reasoning::MtlViolation;
using kestrel::reasoning::Verdict;

namespace {
const std::vector<std::string> kSignals = {"alt_m", "scanning", "speed_mps"};

Verdict run(const std::string& f, const std::vector<std::pair<double, std::vector<double>>>& trace) {
  MtlMonitor m(MtlFormula::parse(f, kSignals));
  Verdict v = Verdict::kPending;
  for (const auto& [t, vals] : trace) v = m.step(t, vals);
  return v;
}
}  // namespace

TEST(Mtl, AlwaysViolatedAtTheFirstBadSample) {
  MtlMonitor m(MtlFormula::parse("always (scanning -> alt_m > 10)", kSignals));
  EXPECT_EQ(m.step(0, std::vector<double>{20, 1, 0}), Verdict::kPending);
  EXPECT_EQ(m.step(1, std::vector<double>{5, 0, 0}), Verdict::kPending);  // not scanning
  EXPECT_EQ(m.step(2, std::vector<double>{5, 1, 0}), Verdict::kViolated);
  EXPECT_DOUBLE_EQ(m.verdict_t_s(), 2);
}

TEST(Mtl, BoundedEventuallyFailsOnlyAfterItsWindow) {
  MtlMonitor m(MtlFormula::parse("eventually[0,2] alt_m > 10", kSignals));
  EXPECT_EQ(m.step(0, std::vector<double>{0, 0, 0}), Verdict::kPending);
  EXPECT_EQ(m.step(1.5, std::vector<double>{0, 0, 0}), Verdict::kPending);
  EXPECT_EQ(m.step(2.0, std::vector<double>{0, 0, 0}), Verdict::kPending);  // 2 is still inside
  EXPECT_EQ(m.step(2.1, std::vector<double>{50, 0, 0}), Verdict::kViolated);
  EXPECT_EQ(run("eventually[0,2] alt_m > 10", {{0, {0, 0, 0}}, {1.9, {11, 0, 0}}}), Verdict::kSatisfied);
}

TEST(Mtl, UntilNeedsTheLeftSideUntilTheRight) {
  const std::string f = "scanning until[0,5] alt_m < 1";
  EXPECT_EQ(run(f, {{0, {10, 1, 0}}, {1, {10, 1, 0}}, {2, {0.5, 0, 0}}}), Verdict::kSatisfied);
  EXPECT_EQ(run(f, {{0, {10, 1, 0}}, {1, {10, 0, 0}}}), Verdict::kViolated);
  EXPECT_EQ(run(f, {{0, {10, 1, 0}}, {6, {0.5, 1, 0}}}), Verdict::kViolated);
}

TEST(Mtl, PastOperatorsUseBoundedHistory) {
  // once[0,1]: a witness at most 1 s old.
  EXPECT_EQ(run("always (alt_m > 5 || once[0,1] scanning)", {{0, {0, 1, 0}}, {0.9, {0, 0, 0}}, {1.5, {0, 0, 0}}}),
            Verdict::kViolated);
  // historically[0,2] with the stream at least 2 s old.
  const std::string held = "eventually (historically[0,2] speed_mps < 30 && once[2,inf] true)";
  EXPECT_EQ(run(held, {{0, {0, 0, 10}}, {1, {0, 0, 10}}, {1.9, {0, 0, 10}}}), Verdict::kPending);
  EXPECT_EQ(run(held, {{0, {0, 0, 10}}, {1, {0, 0, 10}}, {2.0, {0, 0, 10}}}), Verdict::kSatisfied);
  EXPECT_EQ(run(held, {{0, {0, 0, 10}}, {1, {0, 0, 40}}, {2.0, {0, 0, 10}}, {2.9, {0, 0, 10}}}), Verdict::kPending);
  // since: scanning held since alt went above 10.
  const std::string since = "always (scanning since alt_m > 10)";
  EXPECT_EQ(run(since, {{0, {11, 1, 0}}, {1, {3, 1, 0}}, {2, {3, 1, 0}}}), Verdict::kPending);
  EXPECT_EQ(run(since, {{0, {11, 1, 0}}, {1, {3, 0, 0}}}), Verdict::kViolated);
}

TEST(Mtl, ObligationsStayBoundedOverALongStream) {
  MtlMonitor m(MtlFormula::parse("always (eventually[0,3] scanning)", kSignals));
  std::size_t peak = 0;
  for (int i = 0; i < 100000; ++i) {
    double t = i * 0.04;
    bool scan = (i % 50) == 0;  // every 2 s
    ASSERT_EQ(m.step(t, std::vector<double>{0, scan ? 1.0 : 0.0, 0}), Verdict::kPending) << "at t=" << t;
    peak = std::max(peak, m.obligation_size());
  }
  EXPECT_LT(peak, 10u);  // subsumption keeps one pending `eventually` per window
}

TEST(Mtl, NestedNegatedWindowsStayBounded) {
  // Found by the CI fuzz stage: progression rebuilt equal obligations as new objects, and the
  // pointer-only de-duplication let each sample add a copy (exponential in the nesting depth; at
  // depth 4 the obligation had grown to 1.36 M nodes after these 500 samples).
  std::string f = "alt_m > 3";
  for (int i = 0; i < 4; ++i) f = "!eventually (" + f + ")";
  MtlMonitor m(MtlFormula::parse(f, kSignals));
  std::size_t peak = 0;
  for (int i = 0; i < 500; ++i) {
    m.step(i * 0.3, std::vector<double>{static_cast<double>(i % 13), static_cast<double>(i % 2), 0});
    peak = std::max(peak, m.obligation_size());
  }
  EXPECT_LT(peak, 200u) << "obligation grew with the stream";
}

TEST(Mtl, ParseErrorsNameTheColumn) {
  try {
    MtlFormula::parse("always (alt_m > 10 && altitude < 3)", kSignals);
    FAIL();
  } catch (const MtlParseError& e) {
    EXPECT_EQ(e.column, 23);
    EXPECT_NE(std::string(e.what()).find("unknown signal 'altitude'"), std::string::npos);
  }
  EXPECT_THROW(MtlFormula::parse("once[0,1] eventually alt_m > 1", kSignals), MtlParseError);
  EXPECT_THROW(MtlFormula::parse("always[2,1] scanning", kSignals), MtlParseError);
  EXPECT_THROW(MtlFormula::parse("(scanning", kSignals), MtlParseError);
  EXPECT_THROW(MtlFormula::parse("scanning scanning", kSignals), MtlParseError);
}

TEST(Mtl, RuleSetReportsEachViolationEpisode) {
  MtlRuleSet rules(kSignals);
  rules.add("altitude while scanning", "always (scanning -> alt_m > 10)");
  std::vector<MtlViolation> v;
  const double alts[] = {20, 5, 5, 20, 4, 20};
  for (int i = 0; i < 6; ++i) rules.step(i, std::vector<double>{alts[i], 1, 0}, v);
  ASSERT_EQ(v.size(), 2u);  // episodes starting at t=1 and t=4
  EXPECT_EQ(v[0].t_s, 1);
  EXPECT_EQ(v[1].t_s, 4);
}

namespace {
std::string column_error(const std::string& f) {
  try {
    MtlFormula::parse(f, kSignals);
  } catch (const MtlParseError& e) {
    return std::to_string(e.column) + " " + e.what();
  }
  return "parsed";
}
std::string repeat(const std::string& s, int n) {
  std::string r;
  for (int i = 0; i < n; ++i) r += s;
  return r;
}
}  // namespace

// 50,000 nested `!` or `(` overflowed the parser's stack (a segfault of `mission run` and `sim serve`):
// nesting is refused past kMaxFormulaDepth, at the column where it passes the limit.
TEST(Mtl, DeepNestingIsRefusedWithItsColumn) {
  using kestrel::reasoning::kMaxFormulaDepth;
  EXPECT_EQ(column_error(repeat("!", 50000) + "scanning"),
            "129 col 129: a formula nested at most 128 levels deep");
  EXPECT_EQ(column_error(repeat("(", 50000) + "scanning"), "129 col 129: a formula nested at most 128 levels deep");
  EXPECT_NE(column_error(repeat("scanning since ", 1000) + "scanning").find("nested at most 128 levels deep"),
            std::string::npos);
  EXPECT_NE(column_error(repeat("scanning until ", 1000) + "scanning").find("nested at most 128 levels deep"),
            std::string::npos);
  EXPECT_NE(column_error(repeat("scanning until ", 20) + "scanning").find("at most 16 future operators"),
            std::string::npos);
  // A long flat conjunction deepens the tree too (compiling and progressing recurse along it).
  EXPECT_NE(column_error(repeat("scanning && ", 5000) + "scanning").find("nested at most 128 levels deep"), std::string::npos);
  EXPECT_EQ(column_error(std::string(70000, ' ') + "scanning"), "65537 col 65537: a formula of at most 65536 characters");
  // Just inside the limits: parses and runs (127 negations of a true signal: false at once).
  MtlMonitor m(MtlFormula::parse(repeat("!", kMaxFormulaDepth - 1) + "scanning", kSignals));
  EXPECT_EQ(m.step(0, std::vector<double>{0, 1, 0}), Verdict::kViolated);
  EXPECT_EQ(run("(((" + repeat("!!", 20) + "alt_m > 10)))", {{0, {20, 0, 0}}}), Verdict::kSatisfied);
}

// Rules with `always` nested 20 and 60 deep slowed a mission from 1.9 s to 27.7 s: every level was
// progressed again at every sample, and the obligation held one window per level. `always always X` is
// `always X` (untimed, exact), and each shared sub-obligation is progressed once per sample.
TEST(Mtl, NestedAlwaysIsOneWindow) {
  for (int depth : {20, 60}) {
    MtlMonitor m(MtlFormula::parse(repeat("always ", depth) + "alt_m > 5", kSignals));
    for (int i = 0; i < 200; ++i) ASSERT_EQ(m.step(i * 0.01, std::vector<double>{10, 0, 0}), Verdict::kPending);
    EXPECT_LE(m.obligation_size(), 2u) << depth;
    EXPECT_EQ(m.step(2.5, std::vector<double>{1, 0, 0}), Verdict::kViolated);
  }
  MtlMonitor e(MtlFormula::parse(repeat("eventually ", 60) + "alt_m > 5", kSignals));
  EXPECT_EQ(e.step(0, std::vector<double>{1, 0, 0}), Verdict::kPending);
  EXPECT_EQ(e.step(1, std::vector<double>{9, 0, 0}), Verdict::kSatisfied);
}

// Timed windows do not collapse; nesting more than kMaxFutureNesting future operators is refused, and up
// to it the obligation keeps one window per level.
TEST(Mtl, NestedTimedWindowsAreBounded) {
  using kestrel::reasoning::kMaxFutureNesting;
  EXPECT_EQ(column_error(repeat("always[0,10] ", kMaxFutureNesting + 1) + "alt_m > 5"),
            "7 col 7: at most 16 future operators (always, eventually, until) nested in one another");
  MtlMonitor m(MtlFormula::parse(repeat("always[0,10] ", kMaxFutureNesting) + "alt_m > 5", kSignals));
  for (int i = 0; i < 500; ++i) ASSERT_EQ(m.step(i * 0.01, std::vector<double>{10, 0, 0}), Verdict::kPending);
  EXPECT_LE(m.obligation_size(), static_cast<std::size_t>(kMaxFutureNesting) + 1);
  EXPECT_EQ(m.step(5.01, std::vector<double>{1, 0, 0}), Verdict::kViolated);
}
