#include "kestrel/reasoning/chronicle.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "kestrel/traffic/pipeline.hpp"

using namespace kestrel::reasoning;
using namespace kestrel::traffic;

namespace {
std::string error_of(const std::string& text) {
  SymbolTable sym;
  ChronicleSet set;
  try {
    parse_chronicles(text, "f.chron", traffic_vocabulary(), sym, set);
    finalize_chronicles(set, traffic_vocabulary());
  } catch (const ChronicleError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ChronicleParser, StandardChroniclesLoad) {
  SymbolTable sym;
  ChronicleSet set;
  parse_chronicles(standard_traffic_chronicles(), "traffic.chron", traffic_vocabulary(), sym, set);
  finalize_chronicles(set, traffic_vocabulary());
  EXPECT_GE(set.chronicles.size(), 8u);
  // Dependency order: overtake before the reckless overtakes that use it.
  int overtake = -1, reckless = -1;
  for (std::size_t i = 0; i < set.chronicles.size(); ++i) {
    if (set.chronicles[i].name == "overtake") overtake = static_cast<int>(i);
    if (set.chronicles[i].name == "reckless_overtake" && reckless < 0) reckless = static_cast<int>(i);
  }
  EXPECT_LT(overtake, reckless);
}

// Chronicles using chronicles form chains at most kMaxChronicleNesting long, whichever order they are
// defined in (recognition, explanations and the loader's ordering recurse along the chain).
TEST(ChronicleParser, ChainsOfChroniclesAreBounded) {
  auto chain = [](int n, bool top_first) {
    std::vector<std::string> defs;
    defs.push_back("chronicle c0(?a) { event stopped_start(?a) at t1 }\n");
    for (int i = 1; i < n; ++i)
      defs.push_back("chronicle c" + std::to_string(i) + "(?a) { event c" + std::to_string(i - 1) + "(?a) at t1 }\n");
    if (top_first) std::reverse(defs.begin(), defs.end());
    std::string text;
    for (const auto& d : defs) text += d;
    return text;
  };
  EXPECT_EQ(error_of(chain(kMaxChronicleNesting, false)), "");
  EXPECT_EQ(error_of(chain(kMaxChronicleNesting, true)), "");
  EXPECT_EQ(error_of(chain(kMaxChronicleNesting + 2, false)),
            "f.chron:33:1: chronicle c32 ends a chain of more than 32 chronicles using each other (at most 32)");
  EXPECT_NE(error_of(chain(5000, true)).find("ends a chain of more than 32 chronicles"), std::string::npos);
}

TEST(ChronicleParser, StnIsClosed) {
  SymbolTable sym;
  ChronicleSet set;
  parse_chronicles("chronicle c(?a) { event stopped_start(?a) at t1\n event stopped_end(?a) at t2\n"
                   " event stopped_start(?a) at t3\n t2 - t1 in [1, 5]\n t3 - t2 in [2, 3] }",
                   "f", traffic_vocabulary(), sym, set);
  const auto& d = set.chronicles[0].dist;
  EXPECT_DOUBLE_EQ(d[0][2], 8);   // t3 - t1 <= 8
  EXPECT_DOUBLE_EQ(d[2][0], -3);  // t3 - t1 >= 3
}

TEST(ChronicleParser, ErrorsNameFileLineAndColumn) {
  EXPECT_EQ(error_of("chronicle c(?a) {\n  event behnd_start(?a, ?b, ?r) at t1\n}"),
            "f.chron:2:9: unknown event 'behnd_start': neither a primitive event of the stream (anchored, "
            "behind_end, behind_start, beside_end, beside_start, in_crossing_end, in_crossing_start, "
            "in_front_end, in_front_start, lane_end, lane_start, near_crossing_end, near_crossing_start, "
            "on_road_end, on_road_start, oncoming_near_end, oncoming_near_start, opposite_lane_end, "
            "opposite_lane_start, over_limit_end, over_limit_start, stopped_end, stopped_start, turned, "
            "unlinked) nor a chronicle");
  EXPECT_NE(error_of("chronicle c(?a) {\n event stopped_start(?a) at t1\n event stopped_end(?a) at t2\n"
                     " t2 - t1 in [0, 5]\n t1 - t2 in [1, 2]\n}")
                .find("f.chron:5:2: inconsistent temporal constraints"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) {\n event stopped_start(?a) at t1\n event stopped_end(?a) at t2\n}")
                .find("has no upper bound"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) { event stopped_start(?a, ?b) at t1 }").find("f.chron:1:25: event 'stopped_start' takes 1"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) { event stopped_start(?b) at t1 }").find("parameter ?a is not bound"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) { event stopped_start(?a) at t1 no stopped_end(?a) in [t1, t9] }")
                .find("unknown time point 't9'"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) { event stopped_start(?a) at t1").find("f.chron:1:48: expected '}' closing chronicle c, found end of file"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle a(?x) { event b(?x) at t }\nchronicle b(?x) { event a(?x) at t }").find("cycle"),
            std::string::npos);
  EXPECT_NE(error_of("chronicle c(?a) { event stopped_start(?a) at t1 } $").find("f.chron:1:51: unexpected character '$'"),
            std::string::npos);
  EXPECT_EQ(error_of("# comment\nchronicle c(?a) { // another\n event stopped_start(?a) at t1; }"), "");
}
