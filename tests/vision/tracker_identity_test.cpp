// The vehicle tracker's identities in the situations that switched them in the whole loop (docs/TRAFFIC.md
// "The loop closed"): a car driving from one UAV's footprint into the neighbour's keeps its id (the
// hand-over, the two UAVs believing slightly different poses); a car changing lanes in one step (as SUMO
// moves it) keeps its id; a view that starts no tracks (the follower's) still measures them; two cars side by side closer than the merge distance stay two; two cars of the
// same colour, one passing the other a lane apart, keep theirs,
// and each track stays on one car.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "tracker_rig.hpp"

namespace kestrel::vision {
namespace {

using test::Car;
using test::kCentre;
using test::Rig;
using test::RigUav;

const cv::Vec3b kRed(40, 40, 200), kBlue(200, 60, 30);

// Per car (index), the set of track ids whose positions were nearest it (within 2 m); per track, its cars.
struct Votes {
  std::map<int, std::set<std::uint32_t>> ids_of_car;
  std::map<std::uint32_t, std::set<int>> cars_of_track;
  std::map<int, int> frames_of_car;
  void add(const Rig& rig, const std::vector<Car>& cars, const std::vector<TrackPoint>& pts, double t) {
    for (const auto& p : pts) {
      const cv::Point2d en = rig.en(p.position);
      int best = -1;
      double best_d = 2.0;
      for (size_t i = 0; i < cars.size(); ++i) {
        const double d = std::hypot(en.x - cars[i].e_at(t), en.y - cars[i].n_at(t));
        if (d < best_d) best = static_cast<int>(i), best_d = d;
      }
      ids_of_car[best].insert(p.track_id);
      cars_of_track[p.track_id].insert(best);
      ++frames_of_car[best];
    }
  }
  /// `frames` frames of 0.1 s from t = 0, every position the tracker gives voted for its nearest car.
  static Votes of_flight(Rig& rig, VehicleTracker& tr, const std::vector<Car>& cars, int frames) {
    Votes v;
    for (int k = 0; k < frames; ++k) {
      const double t = k * 0.1;
      v.add(rig, cars, tr.step(t, rig.frames(t, cars)), t);
    }
    return v;
  }
};

TEST(TrackerIdentity, ACarDrivingIntoTheNeighboursFootprintKeepsItsId) {
  // Two UAVs 144 m apart (160 m footprints, 16 m overlap), their believed poses off by 0.3 m and 0.3 deg
  // of yaw in opposite directions; the car crosses the overlap at 14 m/s, 10 frames a second.
  Rig rig({RigUav{-72, 0, 0.3, -0.2, 0.3}, RigUav{72, 0, -0.2, 0.3, -0.3}});
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  const std::vector<Car> cars{{-40, -1.6, 14, kRed}, {40, 1.6, -14, kBlue}};
  Votes votes;
  std::set<int> views;
  for (int k = 0; k < 60; ++k) {
    const double t = k * 0.1;
    const auto pts = tr.step(t, rig.frames(t, cars));
    votes.add(rig, cars, pts, t);
    for (const auto& p : pts) views.insert(p.view);
  }
  EXPECT_EQ(views.size(), 2u) << "both views measured";
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(votes.ids_of_car[c].size(), 1u) << "car " << c << " under " << votes.ids_of_car[c].size() << " ids";
    EXPECT_GE(votes.frames_of_car[c], 58) << "car " << c << " not measured in every frame";
  }
  EXPECT_EQ(votes.ids_of_car.count(-1), 0u) << "a position on no car";
  EXPECT_EQ(tr.stats().started, 2u);
}

TEST(TrackerIdentity, AViewThatStartsNoTracksStillMeasuresThem) {
  // Two UAVs over the same stretch; the second's view (a follower's) starts no tracks: the car is
  // started in the first and measured in either — and with only the second view nothing is started.
  Rig rig({RigUav{-72, 0, 0.3, -0.2, 0.3}, RigUav{72, 0, -0.2, 0.3, -0.3}});
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  const std::vector<Car> cars{{-40, -1.6, 14, kRed}};
  Votes votes;
  std::set<int> measured_in;
  for (int k = 0; k < 60; ++k) {
    const double t = k * 0.1;
    auto views = rig.frames(t, cars);
    views[1].start_tracks = false;
    const auto pts = tr.step(t, views);
    votes.add(rig, cars, pts, t);
    for (const auto& p : pts) measured_in.insert(p.view);
  }
  EXPECT_EQ(votes.ids_of_car[0].size(), 1u);
  EXPECT_GE(votes.frames_of_car[0], 58);
  EXPECT_EQ(measured_in, (std::set<int>{0, 1})) << "measured in the second view too";
  VehicleTracker only_second(&rig.roads, kCentre, rig.config());
  const std::vector<Car> east{{40, -1.6, 14, kRed}};  // under the second UAV only
  for (int k = 0; k < 10; ++k) {
    auto views = rig.frames(k * 0.1, east);
    views[1].start_tracks = false;
    EXPECT_TRUE(only_second.step(k * 0.1, views).empty());
  }
  EXPECT_EQ(only_second.stats().started, 0u);
}

TEST(TrackerIdentity, ALaneChangeInOneStepKeepsTheId) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  // SUMO moves a car to the next lane (3.6 m lanes here) between two steps; 14 m/s, 10 frames a second.
  // Its engine, 1.5 m ahead of the centre, is then 3.9 m from the prediction: outside the gate, in the
  // frame where new cars are looked for (every 5th: frame 20).
  Car car{-40, -5.4, 14, kRed};
  car.lane_change_s = 1.95;
  car.n_after_m = -1.8;
  const std::vector<Car> cars{car};
  Votes votes = Votes::of_flight(rig, tr, cars, 50);
  EXPECT_EQ(votes.ids_of_car[0].size(), 1u) << "a new id after the lane change";
  EXPECT_GE(votes.frames_of_car[0], 48);
  EXPECT_EQ(tr.stats().started, 1u);
}

TEST(TrackerIdentity, TwoCarsSideBySideAreNotMergedIntoOne) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  // A tight pass: the faster car 2.4 m beside the slower (closer than the merge distance), both seen.
  const std::vector<Car> cars{{-30, -1.6, 8, kRed}, {-50, -4.0, 16, kBlue}};
  Votes votes = Votes::of_flight(rig, tr, cars, 50);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(votes.ids_of_car[c].size(), 1u) << "car " << c << " under " << votes.ids_of_car[c].size() << " ids";
    EXPECT_GE(votes.frames_of_car[c], 45) << "car " << c;
  }
  EXPECT_EQ(tr.stats().merged, 0u);
}

TEST(TrackerIdentity, SameColouredCarsPassingKeepTheirIds) {
  Rig rig;
  VehicleTracker tr(&rig.roads, kCentre, rig.config());
  // Two red cars a lane apart (3.2 m), the faster overtaking the slower; a third red one the other way.
  const std::vector<Car> cars{{-40, -1.6, 8, kRed}, {-60, -4.8, 18, kRed}, {50, 1.6, -13, kRed}};
  Votes votes = Votes::of_flight(rig, tr, cars, 50);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(votes.ids_of_car[c].size(), 1u) << "car " << c << " under " << votes.ids_of_car[c].size() << " ids";
    EXPECT_GE(votes.frames_of_car[c], 45) << "car " << c;
  }
  for (const auto& [id, cs] : votes.cars_of_track) EXPECT_EQ(cs.size(), 1u) << "track " << id << " on two cars";
  EXPECT_EQ(votes.ids_of_car.count(-1), 0u) << "a position on no car";
}

}  // namespace
}  // namespace kestrel::vision
