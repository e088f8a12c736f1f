#include "kestrel/tasks/coverage.hpp"

#include <gtest/gtest.h>

#include <cmath>

using kestrel::tasks::CameraFootprint;
using kestrel::tasks::coverage_fraction;
using kestrel::tasks::plan_lawnmower;
using V = Eigen::Vector2d;

namespace {
std::vector<V> rect(double w, double h) { return {V(0, 0), V(w, 0), V(w, h), V(0, h)}; }
}  // namespace

TEST(CameraFootprint, SwathFromAltitudeAndFov) {
  CameraFootprint c{90.0, 0.0};
  EXPECT_NEAR(c.swath_width_m(10), 20.0, 1e-9);
  c.overlap = 0.25;
  EXPECT_NEAR(c.line_spacing_m(10), 15.0, 1e-9);
}

TEST(Lawnmower, LinesParallelToLongestEdgeAndAlternating) {
  auto path = plan_lawnmower(rect(200, 100), 20, V(-10, -10));
  ASSERT_EQ(path.size(), 10u);  // 5 lines x 2 ends
  // First line starts at the corner nearest the start point, half a spacing inside.
  EXPECT_NEAR(path[0].x(), 0, 1e-6);
  EXPECT_NEAR(path[0].y(), 10, 1e-6);
  EXPECT_NEAR(path[1].x(), 200, 1e-6);
  // Lines run east-west (the longest edge) and alternate direction.
  for (size_t i = 0; i < path.size(); i += 2) {
    EXPECT_NEAR(path[i].y(), path[i + 1].y(), 1e-6);
    EXPECT_NEAR(path[i].y(), 10 + 20.0 * (i / 2), 1e-6);
    bool eastward = path[i + 1].x() > path[i].x();
    EXPECT_EQ(eastward, (i / 2) % 2 == 0);
  }
}

TEST(Lawnmower, StartsFromTheFarCornerWhenThatIsNearest) {
  auto path = plan_lawnmower(rect(200, 100), 20, V(210, 110));
  EXPECT_NEAR(path.front().x(), 200, 1e-6);
  EXPECT_NEAR(path.front().y(), 90, 1e-6);
}

TEST(Lawnmower, NeverWiderThanRequestedSpacing) {
  auto path = plan_lawnmower(rect(100, 95), 20, V(0, 0));
  ASSERT_GE(path.size(), 4u);
  for (size_t i = 2; i < path.size(); i += 2) EXPECT_LE(std::abs(path[i].y() - path[i - 2].y()), 20.0 + 1e-9);
}

TEST(Lawnmower, RejectsDegenerateInput) {
  EXPECT_THROW(plan_lawnmower({V(0, 0), V(1, 1)}, 10, V(0, 0)), std::invalid_argument);
  EXPECT_THROW(plan_lawnmower(rect(10, 10), 0, V(0, 0)), std::invalid_argument);
}

TEST(Coverage, FullWhenSwathMatchesSpacing) {
  auto poly = rect(200, 100);
  auto path = plan_lawnmower(poly, 20, V(0, 0));
  EXPECT_GT(coverage_fraction(poly, path, 20.5), 0.999);
  // Half-width swaths leave stripes uncovered.
  double half = coverage_fraction(poly, path, 10);
  EXPECT_GT(half, 0.45);
  EXPECT_LT(half, 0.55);
}

TEST(Coverage, TriangleIsPlannedInside) {
  std::vector<V> tri{V(0, 0), V(300, 0), V(150, 200)};
  auto path = plan_lawnmower(tri, 25, V(0, 0));
  for (const auto& p : path) EXPECT_TRUE(kestrel::tasks::point_in_polygon(tri, p * 0.999 + V(150, 60) * 0.001));
  EXPECT_GT(coverage_fraction(tri, path, 40), 0.97);
}
