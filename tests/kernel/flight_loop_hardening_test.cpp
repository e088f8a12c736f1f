// The flight loop's bounds (issue 19, item 5): the geofence check of a path is analytic (a leg
// that leaves between two sample points is caught), a spline path has a bounded number of samples
// whatever its length, and the probe's 5,845 km zig-zag costs bounded memory.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "kestrel/kernel/control/path.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"

using namespace kestrel::kernel;

namespace {
/// The probe's path: 3,247 points zig-zagging 1.8 km apart (5,845 km in all), or its first n points.
std::vector<Eigen::Vector3d> probe_zigzag(int n = 3247) {
  std::vector<Eigen::Vector3d> w;
  for (int i = 0; i < n; ++i) w.emplace_back((i % 2) * 1800.0, i * 2.0, -20);
  return w;
}
}  // namespace

TEST(FlightLoopHardening, AFenceNotchBetweenSamplePointsIsCaught) {
  // A 100 m square with a 0.4 m slit cut in from the north edge down to 10 m.
  Geofence fence({{0, 0}, {100, 0}, {100, 50.2}, {10, 50.2}, {10, 50.6}, {100, 50.6}, {100, 100}, {0, 100}}, 120);
  // The leg crosses the slit; its ends (and a 1 m sampling) are inside.
  std::vector<Eigen::Vector3d> leg{{50, 49.9, -20}, {50, 50.9, -20}};
  auto why = fence.check_path(leg);
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, "geofence: leg 1 leaves the fence at north 50.0 m, east 50.2 m");
  // Beside the slit it is inside.
  EXPECT_FALSE(fence.check_path({{5, 49.9, -20}, {5, 50.9, -20}}).has_value());
}

TEST(FlightLoopHardening, PathChecksReportTheLegTheCeilingAndTheStart) {
  Geofence fence = Geofence::circle(20000, 120);  // the probe's 20 km fence
  EXPECT_FALSE(fence.check_path({{0, 0, -10}, {5000, 0, -50}, {5000, 5000, -100}}).has_value());
  EXPECT_EQ(*fence.check_path({{0, 0, -10}, {5000, 0, -50}, {5000, 5000, -130}}),
            "geofence: leg 2 climbs to 130.0 m, above the 120.0 m ceiling");
  auto out = fence.check_path({{0, 0, -10}, {30000, 0, -50}});
  ASSERT_TRUE(out.has_value());
  EXPECT_NE(out->find("geofence: leg 1 leaves the fence at north 20000.0 m, east 0.0 m"), std::string::npos) << *out;
  EXPECT_NE(fence.check_path({{25000, 0, -10}, {0, 0, -10}})->find("leg 0"), std::string::npos);
  // The probe's zig-zag (5,845 km of 1.8 km legs) stays inside the 20 km fence: 3,246 legs x 32
  // edges, no sampling (the old check looked at 5.8 million points).
  EXPECT_FALSE(fence.check_path(probe_zigzag()).has_value());
}

TEST(FlightLoopHardening, FencesHaveAtMostAThousandVertices) {
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < 1001; ++i) {
    const double a = 2 * std::numbers::pi * i / 1001;
    p.emplace_back(100 * std::cos(a), 100 * std::sin(a));
  }
  EXPECT_THROW(Geofence(p, 120), std::invalid_argument);
  p.pop_back();
  EXPECT_NO_THROW(Geofence(p, 120));
}

TEST(FlightLoopHardening, ASplinePathHasBoundedSamplesWhateverItsLength) {
  // The probe took 2.6 GB: 23 million samples of 0.25 m. Now its 3,247 points are refused (the
  // protocol's 1,000 long before), and 2,000 of them (3,600 km) take at most kMaxSamples (1.8 MB).
  EXPECT_THROW(SplinePath(probe_zigzag(), PathLimits{}), std::invalid_argument);
  const auto zz = probe_zigzag(2000);
  double polyline_m = 0;
  for (size_t i = 1; i < zz.size(); ++i) polyline_m += (zz[i] - zz[i - 1]).norm();
  SplinePath huge(zz, PathLimits{});
  EXPECT_LE(huge.samples().size(), SplinePath::kMaxSamples);
  EXPECT_GT(huge.spacing_m(), 0.25);
  // The rounded corners cut a few metres off each of the 1,998 hairpins.
  EXPECT_LT(huge.length_m(), polyline_m);
  EXPECT_GT(huge.length_m(), polyline_m - 1998 * 12.0);
  EXPECT_LT(huge.distance_to({1800, 2, -20}), 10.0);  // still the same geometry, corners rounded
  SplinePath longest_accepted(probe_zigzag(1001), PathLimits{});
  EXPECT_LE(longest_accepted.samples().size(), SplinePath::kMaxSamples);
  // A short path keeps the fine spacing.
  SplinePath small({{0, 0, -10}, {100, 0, -10}, {100, 100, -10}}, PathLimits{});
  EXPECT_DOUBLE_EQ(small.spacing_m(), 0.25);
  std::vector<Eigen::Vector3d> too_many;
  for (int i = 0; i <= static_cast<int>(SplinePath::kMaxWaypoints); ++i) too_many.emplace_back(i, (i % 2) * 5.0, -10);
  EXPECT_THROW(SplinePath(too_many, PathLimits{}), std::invalid_argument);
}
