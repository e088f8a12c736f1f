// Online HMM matcher on synthetic tracks over the T-junction fixture (deterministic noise): right
// road and direction, turns, off-road, outliers, lag bound, several tracks interleaved.
#include "kestrel/gis/map_matching.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "test_util.hpp"

namespace kestrel::gis {
namespace {

class Matching : public ::testing::Test {
 protected:
  void SetUp() override { net = test::geojson_network("tjunction.geojson", rep); }
  // Observation at local (e, n) plus noise, as WGS84.
  Observation obs(double t, const std::string& id, double e, double n, double sigma = 0) {
    std::normal_distribution<double> g(0, sigma > 0 ? sigma : 1);
    double de = sigma > 0 ? g(rng) : 0, dn = sigma > 0 ? g(rng) : 0;
    auto ll = net.to_wgs84({e + de, n + dn, 0});
    return {t, id, ll.lat_deg, ll.lon_deg};
  }
  Enu node(double lat, double lon) { return net.to_local({lat, lon, 0}); }
  // Track `id` with a constant bias (be, bn) along the middle of main's eastbound lane to the
  // junction, then north along side, a fix every 2.5 m and 0.25 s from time t (advanced).
  void drive_east_then_north(OnlineMatcher& m, const std::string& id, double& t, double be, double bn,
                             std::vector<MatchResult>& out) {
    const Enu w = node(58.4, 15.6), j = node(58.4, 15.602);
    for (double e = w.e_m + 5; e < j.e_m - 8; e += 2.5, t += 0.25)
      m.push(obs(t, id, e + be, w.n_m - 1.75 + bn, 0.5), out);
    for (double n = j.n_m + 10; n < j.n_m + 215; n += 2.5, t += 0.25)
      m.push(obs(t, id, j.e_m + be, n + bn, 0.5), out);
  }
  ImportReport rep;
  RoadNetwork net;
  std::mt19937 rng{7};
};

TEST_F(Matching, EastboundOnMainThenLeftIntoSide) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  Enu w = node(58.4, 15.6), j = node(58.4, 15.602);
  std::vector<std::pair<std::string, Direction>> truth;
  double t = 0;
  for (double e = w.e_m + 5; e < j.e_m - 8; e += 8, t += 1) {
    m.push(obs(t, "car", e, w.n_m - 1.7, 2.5), out);
    truth.push_back({"main", Direction::forward});
  }
  for (double n = j.n_m + 10; n < j.n_m + 200; n += 8, t += 1) {
    m.push(obs(t, "car", j.e_m + 0.5, n, 2.5), out);
    truth.push_back({"side", Direction::forward});
  }
  m.flush(out);
  ASSERT_EQ(out.size(), truth.size());
  int right = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].t_s, static_cast<double>(i));
    right += out[i].road_id == truth[i].first && out[i].direction == truth[i].second;
    EXPECT_GT(out[i].p, 0);
    EXPECT_LE(out[i].p, 1.0 + 1e-12);
  }
  EXPECT_GE(right, static_cast<int>(out.size()) - 1);
  // along-road position increases on main; lane 0 (the only forward lane)
  EXPECT_LT(out[1].s_m, out[5].s_m);
  EXPECT_EQ(out[3].lane, 0);
}

TEST_F(Matching, WestboundIsBackwardWithPositiveOffsetOnTheRight) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  Enu e0 = node(58.4, 15.6038);
  for (int k = 0; k < 50; ++k) m.push(obs(k, "w", e0.e_m - 4.0 * k, e0.n_m + 1.7), out);
  m.flush(out);
  ASSERT_EQ(out.size(), 50u);
  for (const auto& r : out) {
    EXPECT_EQ(r.road_id, "main");
    EXPECT_EQ(r.direction, Direction::backward);
    EXPECT_NEAR(r.offset_m, 1.7, 0.05);  // north of the road is right of westward travel
  }
  EXPECT_GT(out.front().s_m, out.back().s_m);
  // the positions near x = 15.602 are in the crossing
  bool crossing = false;
  for (const auto& r : out) crossing = crossing || (r.in_crossing && r.crossing_id == "x0");
  EXPECT_TRUE(crossing);
}

TEST_F(Matching, OffRoadPositionsAndBadInputAreReportedNotThrown) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  Enu w = node(58.4, 15.6);
  m.push(obs(0, "a", w.e_m + 10, w.n_m), out);
  m.push(obs(1, "a", w.e_m + 20, w.n_m + 300), out);  // far from any road
  m.push({2, "a", std::nan(""), 15.6}, out);
  m.push({3, "a", 95.0, 15.6}, out);
  m.push(obs(2.5, "a", w.e_m + 30, w.n_m), out);  // time going backwards
  m.flush(out);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(out[0].road_id, "main");
  EXPECT_TRUE(out[1].road_id.empty());
  EXPECT_FALSE(out[1].on_road());
  EXPECT_EQ(out[1].lane, -1);
  EXPECT_EQ(out[1].p, 0);
  EXPECT_TRUE(out[2].road_id.empty());
  EXPECT_TRUE(out[3].road_id.empty());
  EXPECT_EQ(out[4].road_id, "main");
}

TEST_F(Matching, AnOutlierDoesNotBreakTheTrack) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  Enu w = node(58.4, 15.6);
  for (int k = 0; k < 12; ++k) {
    double e = w.e_m + 5 + 9 * k;
    double n = w.n_m - 1.7 + (k == 6 ? 26.0 : 0.0);  // one wild fix
    m.push(obs(k, "o", e, n), out);
  }
  m.flush(out);
  ASSERT_EQ(out.size(), 12u);
  for (int k = 0; k < 12; ++k)
    if (k != 6) {
      EXPECT_EQ(out[k].road_id, "main") << k;
      EXPECT_EQ(out[k].direction, Direction::forward) << k;
    }
}

TEST_F(Matching, ResultsComeWithinTheLagAndTracksInterleave) {
  MatcherConfig cfg;
  cfg.lag = 3;
  cfg.lag_s = 2;  // at 1 Hz the 3 fixes (3 s) are the longer bound
  OnlineMatcher m(net, cfg);
  std::vector<MatchResult> out;
  Enu w = node(58.4, 15.6), x = node(58.4, 15.6038);
  for (int k = 0; k < 10; ++k) {
    m.push(obs(k, "east", w.e_m + 5 + 9 * k, w.n_m - 1.7), out);
    m.push(obs(k, "west", x.e_m - 9 * k, x.n_m + 1.7), out);
    EXPECT_LE(m.pending(), 2u * (3u + 1u));  // lag columns + the newest fix waiting for its next
  }
  EXPECT_EQ(out.size() + m.pending(), 20u);
  m.flush("east", out);
  m.flush(out);
  EXPECT_EQ(m.pending(), 0u);
  ASSERT_EQ(out.size(), 20u);
  double last_east = -1, last_west = -1;
  for (const auto& r : out) {
    EXPECT_EQ(r.road_id, "main");
    if (r.track_id == "east") {
      EXPECT_EQ(r.direction, Direction::forward);
      EXPECT_GT(r.t_s, last_east);
      last_east = r.t_s;
    } else {
      EXPECT_EQ(r.direction, Direction::backward);
      EXPECT_GT(r.t_s, last_west);
      last_west = r.t_s;
    }
  }
}

// At 20 Hz, lag 3 would be 0.15 s of look-ahead: a fix also waits until its newer fixes span
// lag_s (2 s here), and no more than 16 x lag fixes are ever kept.
TEST_F(Matching, AtHighRatesTheLagIsAlsoATime) {
  const Enu w = node(58.4, 15.6);
  MatcherConfig cfg;
  cfg.lag = 3;
  cfg.lag_s = 2;
  cfg.aggregate_s = 0;  // one column per fix
  OnlineMatcher m(net, cfg);
  std::vector<MatchResult> out;
  for (int k = 0; k < 100; ++k) {
    m.push(obs(k * 0.05, "car", w.e_m + 5 + 0.5 * k, w.n_m - 1.75), out);
    if (k < 40) {
      EXPECT_TRUE(out.empty()) << k;  // fix 0 is decided when fix 40 (2.0 s later) comes
    }
    EXPECT_LE(m.pending(), 41u);
  }
  EXPECT_EQ(out.size(), 100u - 40u);
  cfg.lag_s = 1000;
  OnlineMatcher capped(net, cfg);
  for (int k = 0; k < 100; ++k) capped.push(obs(k * 0.05, "car", w.e_m + 5 + 0.5 * k, w.n_m - 1.75), out);
  EXPECT_EQ(capped.pending(), 48u);
}

// At 20 Hz with the default aggregate_s (0.5 s) ten fixes make one column, but every fix gets its
// own result, at its own time and its own place along the road.
TEST_F(Matching, FixesAggregatedIntoOneColumnStillGetOneResultEach) {
  const Enu w = node(58.4, 15.6);
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  for (int k = 0; k < 200; ++k) {
    m.push(obs(k * 0.05, "car", w.e_m + 5 + 0.5 * k, w.n_m - 1.75), out);
    EXPECT_EQ(out.size() + m.pending(), static_cast<size_t>(k + 1));
  }
  m.flush(out);
  ASSERT_EQ(out.size(), 200u);
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_DOUBLE_EQ(out[i].t_s, static_cast<double>(i) * 0.05);
    EXPECT_EQ(out[i].road_id, "main");
    EXPECT_EQ(out[i].direction, Direction::forward);
    if (i > 0) {
      EXPECT_NEAR(out[i].s_m - out[i - 1].s_m, 0.5, 0.05) << i;  // no steps at column borders
    }
    EXPECT_NEAR(out[i].offset_m, 1.75, 0.05);
  }
  // a NaN fix in the middle of a group ends the group and is reported off-road on its own
  OnlineMatcher m2(net);
  std::vector<MatchResult> out2;
  for (int k = 0; k < 40; ++k) {
    if (k == 13) {
      m2.push({k * 0.05, "car", std::nan(""), 0}, out2);
      continue;
    }
    m2.push(obs(k * 0.05, "car", w.e_m + 5 + 0.5 * k, w.n_m - 1.75), out2);
  }
  m2.flush(out2);
  ASSERT_EQ(out2.size(), 40u);
  for (size_t i = 0; i < out2.size(); ++i) {
    EXPECT_DOUBLE_EQ(out2[i].t_s, static_cast<double>(i) * 0.05);
    EXPECT_EQ(out2[i].on_road(), i != 13) << i;
  }
}

TEST_F(Matching, StoppedVehicleKeepsItsDirection) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  Enu w = node(58.4, 15.6);
  double e = w.e_m + 10;
  int t = 0;
  for (; t < 6; ++t, e += 8) m.push(obs(t, "s", e, w.n_m - 1.7, 1.5), out);
  for (int k = 0; k < 30; ++k, ++t) m.push(obs(t, "s", e, w.n_m - 1.7, 3.0), out);  // waiting, noisy
  for (int k = 0; k < 4; ++k, ++t, e += 8) m.push(obs(t, "s", e, w.n_m - 1.7, 1.5), out);
  m.flush(out);
  int forward = 0;
  for (const auto& r : out) forward += r.road_id == "main" && r.direction == Direction::forward;
  EXPECT_GE(forward, static_cast<int>(out.size()) - 2);
}

// A tracker's rate: 20 fixes a second at 10 m/s, 2.5 m spread per axis. The vehicle moves 0.5 m
// between fixes while the fixes jump by several metres; the chain must hold through the turn (a
// speed bound without room for the noise made most steps impossible and decided them one by one).
TEST_F(Matching, TwentyHertzTrackThroughTheTurnStaysOnItsRoads) {
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  const Enu w = node(58.4, 15.6), j = node(58.4, 15.602);
  std::vector<std::string> truth;
  double t = 0;
  for (double e = w.e_m + 5; e < j.e_m - 4; e += 0.5, t += 0.05) {
    m.push(obs(t, "car", e, w.n_m - 1.75, 2.5), out);
    truth.push_back("main");
  }
  for (double n = j.n_m + 4; n < j.n_m + 150; n += 0.5, t += 0.05) {
    m.push(obs(t, "car", j.e_m, n, 2.5), out);
    truth.push_back("side");
  }
  m.flush(out);
  ASSERT_EQ(out.size(), truth.size());
  int right = 0, backward = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    right += out[i].road_id == truth[i];
    backward += out[i].direction == Direction::backward;
  }
  EXPECT_GE(right, static_cast<int>(out.size() * 0.98));
  EXPECT_LE(backward, static_cast<int>(out.size() * 0.01));
}

// A car waits, then drives east, its fixes 4.5 m north of its lane (over the westbound lane): while
// it stands, its side of the road says westbound; once it moves, the direction of motion must turn
// the chain round where the car is, not only at the road's end.
TEST_F(Matching, AChainOnTheWrongDirectionTurnsRoundOnceTheCarMoves) {
  MatcherConfig cfg;
  cfg.bias_estimation = false;
  OnlineMatcher m(net, cfg);
  std::vector<MatchResult> out;
  const Enu w = node(58.4, 15.6);
  const double n = w.n_m - 1.75 + 4.5;
  double t = 0, e = w.e_m + 20;  // far enough from the road's end that turning there is no way out
  for (; t < 3; t += 0.05) m.push(obs(t, "car", e, n, 1.0), out);
  for (; t < 12; t += 0.05, e += 0.5) m.push(obs(t, "car", e, n, 1.0), out);  // ends before the junction
  m.flush(out);
  ASSERT_GT(out.size(), 100u);
  int forward = 0;
  for (size_t i = out.size() - 100; i < out.size(); ++i)
    forward += out[i].road_id == "main" && out[i].direction == Direction::forward;
  EXPECT_GE(forward, 97);
}

// A constant geolocation bias (2.5 m east, 2 m south) shows up beside the lanes: on the eastbound
// lane of main as 2 m to the right of travel, on the northbound side road as 2.5 m to the right.
// Seen on both headings, the estimate recovers both components and later fixes are corrected, so
// their offsets come back to the middle of the lane.
TEST_F(Matching, ConstantBiasIsEstimatedAndRemoved) {
  const double be = 2.5, bn = -2.0;
  const auto run = [&](bool estimate) {
    MatcherConfig cfg;
    cfg.bias_estimation = estimate;
    OnlineMatcher m(net, cfg);
    std::vector<MatchResult> out;
    rng.seed(11);
    double t = 0;
    drive_east_then_north(m, "car", t, be, bn, out);
    m.flush(out);
    return out;
  };
  const auto with = run(true), without = run(false);
  ASSERT_EQ(with.size(), without.size());
  const MatchResult& last = with.back();
  EXPECT_NEAR(last.bias_e_m, be, 0.6);
  EXPECT_NEAR(last.bias_n_m, bn, 0.6);
  EXPECT_EQ(without.back().bias_e_m, 0);
  EXPECT_EQ(without.back().bias_n_m, 0);
  // side is one lane wide: its middle is offset 0
  double off_with = 0, off_without = 0;
  for (size_t i = with.size() - 20; i < with.size(); ++i) {
    ASSERT_EQ(with[i].road_id, "side");
    ASSERT_EQ(without[i].road_id, "side");
    off_with += std::abs(with[i].offset_m) / 20;
    off_without += std::abs(without[i].offset_m) / 20;
  }
  EXPECT_GT(off_without, 2.0);
  EXPECT_LT(off_with, 0.8);
  // the estimate only ever uses decided fixes: the first results carry no correction
  EXPECT_EQ(with.front().bias_e_m, 0);
}

// The tracks come from one sensor: a tracker loss restarts the car under a new track id with the same
// camera offset. With shared_bias the new track's first fixes are already corrected by what the earlier
// track showed (its offsets back in the middle of the lane); each track on its own starts from zero.
TEST_F(Matching, ANewTrackStartsFromTheSensorsBias) {
  const Enu j = node(58.4, 15.602);
  const double be = 2.5, bn = -2.0;
  const auto run = [&](bool shared) {
    MatcherConfig cfg;
    cfg.shared_bias = shared;
    OnlineMatcher m(net, cfg);
    std::vector<MatchResult> out;
    rng.seed(12);
    double t = 0;
    drive_east_then_north(m, "first", t, be, bn, out);
    m.flush(out);
    out.clear();
    t += 2;
    for (double n = j.n_m + 10; n < j.n_m + 60; n += 2.5, t += 0.25)
      m.push(obs(t, "second", j.e_m + be, n + bn, 0.5), out);
    m.flush(out);
    return out;
  };
  const auto shared = run(true), own = run(false);
  ASSERT_EQ(shared.size(), own.size());
  ASSERT_GE(shared.size(), 10u);
  EXPECT_NEAR(shared.front().bias_e_m, be, 0.8);
  EXPECT_NEAR(shared.front().bias_n_m, bn, 0.8);
  EXPECT_EQ(own.front().bias_e_m, 0);
  double off_shared = 0, off_own = 0;
  for (size_t i = 0; i < 8; ++i) {
    ASSERT_EQ(shared[i].road_id, "side");
    off_shared += std::abs(shared[i].offset_m) / 8;
    off_own += std::abs(own[i].offset_m) / 8;
  }
  EXPECT_LT(off_shared, 1.0);
  EXPECT_GT(off_own, 1.5);
}

// Settings that make no sense do not make the matcher divide by zero or stall.
TEST_F(Matching, NonsenseSettingsAreTamed) {
  const Enu w = node(58.4, 15.6);
  MatcherConfig cfg;
  cfg.bias_prior_m = 0;  // would be an infinite regularisation
  cfg.bias_memory_s = -5;
  cfg.lag_s = std::nan("");
  cfg.aggregate_s = -1;
  OnlineMatcher m(net, cfg);
  std::vector<MatchResult> out;
  for (int k = 0; k < 60; ++k) m.push(obs(k, "car", w.e_m + 5 + 3 * k, w.n_m - 1.75, 1.0), out);
  m.flush(out);
  ASSERT_EQ(out.size(), 60u);
  for (const auto& r : out) {
    EXPECT_EQ(r.road_id, "main");
    EXPECT_TRUE(std::isfinite(r.s_m) && std::isfinite(r.offset_m));
    EXPECT_EQ(r.bias_e_m, 0);
  }
}

// Two one-way roads meeting end to end (a way-to-way joint, no junction area). Fixes along the
// road alternate 3 m ahead of and behind the true position, and the fix 3 m before the joint is 9 m
// ahead, 6 m beyond the joint: the plain decision puts it on the next road, the along-path smoothing
// of the decided chain puts it back.
// Two one-way roads A and B, about 200 m each, meeting straight on at a joint (15.6034 E).
RoadNetwork joint_network() {
  const char* text = R"({"type":"FeatureCollection","features":[
    {"type":"Feature","properties":{"id":"A","oneway":true,"lanes":1},
     "geometry":{"type":"LineString","coordinates":[[15.6,58.4],[15.6034,58.4]]}},
    {"type":"Feature","properties":{"id":"B","oneway":true,"lanes":1},
     "geometry":{"type":"LineString","coordinates":[[15.6034,58.4],[15.6068,58.4]]}}]})";
  ImportReport rep;
  RoadNetworkBuilder b;
  read_geojson_text(text, "joint.geojson", b, rep);
  return std::move(b).build(rep);
}

TEST(MatchingSmoothing, RoadChangeAtAJointIsPlacedAtTheRightFix) {
  const RoadNetwork net = joint_network();
  const Enu a0 = net.to_local({58.4, 15.6, 0}), joint = net.to_local({58.4, 15.6034, 0});
  const auto run = [&](double smooth_s) {
    MatcherConfig cfg;
    cfg.smooth_window_s = smooth_s;
    OnlineMatcher m(net, cfg);
    std::vector<MatchResult> out;
    std::vector<std::string> truth;
    // true positions 3 m, 13 m, ... before the joint and 7 m, 17 m, ... beyond it
    const double first = joint.e_m - 3 - 10 * 15;
    for (int k = 0; k < 31; ++k) {
      const double e = first + 10 * k;
      const double noise = k == 15 ? 9.0 : (k % 2 == 0 ? 3.0 : -3.0);
      const auto ll = net.to_wgs84({e + noise, a0.n_m, 0});
      m.push({static_cast<double>(k), "car", ll.lat_deg, ll.lon_deg}, out);
      truth.push_back(e < joint.e_m ? "A" : "B");
    }
    m.flush(out);
    int wrong = 0;
    for (size_t i = 0; i < out.size(); ++i) wrong += out[i].road_id != truth[i];
    return wrong;
  };
  EXPECT_GE(run(0), 1);  // the plain decision follows the fix over the joint
  EXPECT_EQ(run(5), 0);
}

// At a tracker's 20 Hz, fixes are matched in groups of half a second (aggregate_s): 5 m at 10 m/s,
// so a group often spans a joint. Each fix is put on its own side of it, from the fitted motion
// along the path at its own time, not on the road its group was decided on.
TEST(MatchingSmoothing, FixesOfAGroupSpanningAJointAreEachOnTheirSide) {
  const RoadNetwork net = joint_network();
  const Enu a0 = net.to_local({58.4, 15.6, 0}), joint = net.to_local({58.4, 15.6034, 0});
  OnlineMatcher m(net);
  std::vector<MatchResult> out;
  std::vector<std::string> truth;
  const double first = joint.e_m - 0.5 * 205 - 0.25;  // the joint falls inside the group of fixes 200-209
  for (int k = 0; k < 400; ++k) {
    const double e = first + 0.5 * k;
    const double across = (k % 3 - 1) * 0.8;
    const auto ll = net.to_wgs84({e, a0.n_m + across, 0});
    m.push({k * 0.05, "car", ll.lat_deg, ll.lon_deg}, out);
    truth.push_back(e < joint.e_m ? "A" : "B");
  }
  m.flush(out);
  ASSERT_EQ(out.size(), truth.size());
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].road_id, truth[i]) << "fix " << i;
    const double s_true = first + 0.5 * static_cast<double>(i) - (truth[i] == "A" ? a0.e_m : joint.e_m);
    EXPECT_NEAR(out[i].s_m, s_true, 0.3) << "fix " << i;
  }
}

}  // namespace
}  // namespace kestrel::gis
