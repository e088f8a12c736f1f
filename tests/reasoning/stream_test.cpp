#include "kestrel/reasoning/stream.hpp"

#include <gtest/gtest.h>

using namespace kestrel::reasoning;

TEST(ReorderBuffer, ReleasesInTimeOrderWithinTheDelayAndCountsLateSamples) {
  std::vector<double> out, late;
  StreamPolicy p;
  p.max_delay_s = 1.0;
  ReorderBuffer<int> b(p, [&](const Sample<int>& s) { out.push_back(s.t_s); },
                       [&](const Sample<int>& s) { late.push_back(s.t_s); });
  for (double t : {0.0, 0.5, 0.2, 1.4, 0.9, 2.6, 0.1, 3.0}) b.push({t, 0});
  b.flush();
  EXPECT_EQ(out, (std::vector<double>{0.0, 0.2, 0.5, 0.9, 1.4, 2.6, 3.0}));
  EXPECT_EQ(late, (std::vector<double>{0.1}));  // 0.1 arrived after 1.4 was released
  EXPECT_EQ(b.stats().late, 1u);
  EXPECT_EQ(b.stats().in, 8u);
  EXPECT_EQ(b.stats().out, 7u);
}

TEST(ReorderBuffer, BoundedCapacityForcesEarlyRelease) {
  std::vector<double> out;
  StreamPolicy p;
  p.max_delay_s = 100;
  p.reorder_capacity = 3;
  ReorderBuffer<int> b(p, [&](const Sample<int>& s) { out.push_back(s.t_s); }, [](const Sample<int>&) {});
  for (double t : {1.0, 2.0, 3.0, 4.0, 5.0}) b.push({t, 0});
  EXPECT_EQ(out, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(b.stats().forced, 2u);
}

TEST(GapCounter, CountsGapsLongerThanThePolicyAllows) {
  StreamPolicy p;
  p.sample_period_s = 0.1;
  GapCounter g(p);
  EXPECT_FALSE(g.observe(0));
  EXPECT_FALSE(g.observe(0.1));
  EXPECT_TRUE(g.observe(0.5));
}
