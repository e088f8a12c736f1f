// The vehicle tracker on rendered colour and thermal frames (80 m, nadir): automatic initialisation on
// cars on the road (not on a warm car parked in a field), manual initialisation by pixel, positions
// geolocated within a metre of the truth with their covariance, loss after two missed frames, the
// identity kept through a short occlusion, several targets with distinct identities.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tracker_rig.hpp"

namespace kestrel::vision {
namespace {

using test::Car;
using test::kCentre;
using test::Rig;

const cv::Vec3b kRed(40, 40, 200), kBlue(200, 60, 30), kYellow(30, 200, 230);

TEST(Tracker, StartsOnCarsOnTheRoadOnlyAndGeolocatesThem) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  const std::vector<Car> cars{{-20, -1.6, 15, kRed}, {25, 1.6, -12, kBlue}};
  SceneObject parked;  // warm engine, car-sized, in the field 30 m north of the road
  parked.kind = ObjectKind::Car;
  parked.n_m = 30;
  parked.temperature_c = 60;
  parked.colour_bgr = kYellow;
  double worst_m = 0;
  std::map<std::uint32_t, int> seen;
  for (int k = 0; k < 25; ++k) {
    const double t = k * 0.04;
    for (const auto& p : tr.step(t, rig.frames(t, cars, {parked}))) {
      ++seen[p.track_id];
      const cv::Point2d en = rig.en(p.position);
      EXPECT_LT(std::abs(en.y), 5) << "a track off the road (the parked car?)";
      double err = 1e9;
      for (const auto& c : cars) err = std::min(err, std::hypot(en.x - c.e_at(t), en.y - c.n_at(t)));
      worst_m = std::max(worst_m, err);
      EXPECT_GT(p.cov_ne_m2(0, 0), 0);
      EXPECT_GT(p.cov_ne_m2(1, 1), 0);
    }
  }
  EXPECT_EQ(seen.size(), 2u);
  for (const auto& [id, n] : seen) EXPECT_EQ(n, 25) << "track " << id << " missed frames";
  EXPECT_LT(worst_m, 1.0);
}

TEST(Tracker, ManualStartByPixelWithoutAutomaticInitialisation) {
  Rig rig;
  TrackerConfig cfg = rig.config();
  cfg.init_every = 0;
  VehicleTracker tr(&rig.roads, kCentre, cfg);
  const std::vector<Car> cars{{-20, -1.6, 15, kRed}, {25, 1.6, -12, kBlue}};
  auto views = rig.frames(0, cars);
  EXPECT_TRUE(tr.step(0, views).empty());
  // The blue car's engine: about (25 - 1.5) m east, 1.6 m north of the centre at 4 px per metre.
  const cv::Point2d px(319.5 + 23.5 * 4, 239.5 - 1.6 * 4);
  const auto id = tr.start_track(views, 0, px, 0);
  ASSERT_TRUE(id.has_value());
  EXPECT_FALSE(tr.start_track(views, 0, {20, 20}, 0).has_value()) << "nothing warm in the corner";
  for (int k = 1; k < 20; ++k) {
    const double t = k * 0.04;
    const auto pts = tr.step(t, rig.frames(t, cars));
    ASSERT_EQ(pts.size(), 1u);
    EXPECT_EQ(pts[0].track_id, *id);
    EXPECT_NEAR(rig.en(pts[0].position).x, cars[1].e_at(t), 1.0);
  }
}

TEST(Tracker, LostAfterTwoMissedFramesAndDroppedAfterTheReacquireTime) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  const std::vector<Car> cars{{0, -1.6, 10, kRed}};
  for (int k = 0; k < 10; ++k) tr.step(k * 0.04, rig.frames(k * 0.04, cars));
  ASSERT_EQ(tr.live().size(), 1u);
  tr.step(0.40, rig.frames(0.40, {}));
  EXPECT_EQ(tr.live().size(), 1u) << "one miss: still tracked";
  tr.step(0.44, rig.frames(0.44, {}));
  EXPECT_TRUE(tr.live().empty()) << "two misses: lost";
  EXPECT_EQ(tr.stats().lost, 1u);
  const auto id = tr.stats().started;
  for (int k = 12; k < 100; ++k) tr.step(k * 0.04, rig.frames(k * 0.04, {}));
  EXPECT_EQ(tr.stats().dropped, id);
}

TEST(Tracker, KeepsTheIdentityThroughAShortOcclusion) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  const std::vector<Car> cars{{-30, -1.6, 14, kRed}, {30, 1.6, -14, kBlue}};
  std::map<std::uint32_t, double> last_e;
  auto run = [&](int k0, int k1, const std::vector<Car>& visible) {
    for (int k = k0; k < k1; ++k) {
      const double t = k * 0.04;
      for (const auto& p : tr.step(t, rig.frames(t, visible))) last_e[p.track_id] = rig.en(p.position).x;
    }
  };
  run(0, 10, cars);
  ASSERT_EQ(last_e.size(), 2u);
  const auto ids = last_e;
  run(10, 35, {cars[1]});  // the red car hidden for one second (under a bridge)
  EXPECT_EQ(tr.live().size(), 1u);
  last_e.clear();
  run(35, 60, cars);
  ASSERT_EQ(last_e.size(), 2u) << "no new identity for the car seen again";
  for (const auto& [id, e] : last_e) EXPECT_TRUE(ids.count(id));
  EXPECT_EQ(tr.stats().reacquired, 1u);
}

TEST(Tracker, SeveralTargetsKeepDistinctIdentitiesWhilePassing) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  // Two cars in adjacent lanes, the faster passing the slower; a third the other way.
  const std::vector<Car> cars{{-40, -1.6, 9, kRed}, {-55, -4.8, 17, kBlue}, {40, 3.2, -13, kYellow}};
  std::map<std::uint32_t, std::map<int, int>> votes;  // track -> car -> frames
  for (int k = 0; k < 100; ++k) {
    const double t = k * 0.04;
    for (const auto& p : tr.step(t, rig.frames(t, cars))) {
      const cv::Point2d en = rig.en(p.position);
      int best = -1;
      double best_d = 2.0;
      for (int i = 0; i < 3; ++i) {
        const double d = std::hypot(en.x - cars[static_cast<size_t>(i)].e_at(t), en.y - cars[static_cast<size_t>(i)].n_at(t));
        if (d < best_d) best = i, best_d = d;
      }
      ++votes[p.track_id][best];
    }
  }
  EXPECT_EQ(votes.size(), 3u);
  for (const auto& [id, v] : votes) EXPECT_EQ(v.size(), 1u) << "track " << id << " changed car";
}

}  // namespace
}  // namespace kestrel::vision
