// The search-and-rescue mission flown: two UAVs from their pads over a random scene (a seed not tuned
// on), in lockstep on one executive. Both land on their pads, never come closer than 10 m, cover the
// area, and the merged saliency map holds every body with few false positives; each confirmation is
// an event in the UAV's chart trace at the time the map confirmed it.
#include <gtest/gtest.h>

#include <sstream>

#include <nlohmann/json.hpp>

#include "kestrel/hcsm/trace.hpp"
#include "kestrel/tasks/sar.hpp"

using namespace kestrel;
using namespace kestrel::tasks;

namespace {

SarConfig config(std::uint64_t seed) {
  SarConfig c;
  c.scene = random_sar_scene(seed);
  c.mission.area = default_area();
  c.mission.chart = std::string(KESTREL_SOURCE_DIR) + "/tasks/charts/push_button_mission.scxml";
  return c;
}

}  // namespace

TEST(SarMission, TwoUavsFindTheBodiesAndLandOnTheirPads) {
  const SarConfig c = config(201);  // a report seed (docs/MISSIONS.md), not one tuned on
  std::ostringstream traces[2];
  hcsm::JsonlTraceSink sinks[2] = {hcsm::JsonlTraceSink(traces[0]), hcsm::JsonlTraceSink(traces[1])};
  SarObserver obs;
  obs.trace = [&](int i) { return static_cast<hcsm::TraceSink*>(&sinks[i]); };
  std::vector<int> samples(2, 0);
  obs.telemetry = [&](int i, const TelemetrySample&) { ++samples[i]; };
  // The per-step hook (a ground station's feed): every 0.5 s, both UAVs, footprints while scanning.
  obs.step_period_s = 0.5;
  int steps = 0, footprints = 0, late_steps = 0;
  SarStep last;
  obs.step = [&](const SarStep& s) {
    if (steps > 0 && s.t_s <= last.t_s) ++late_steps;
    ++steps;
    for (const auto& u : s.uavs) footprints += u.footprint.size() == 4 && u.sample.mode == "scan";
    last = s;
  };
  kernel::VirtualClock clock;
  const SarResult r = run_sar_mission(c, clock, obs);

  ASSERT_EQ(r.uavs.size(), 2u);
  EXPECT_TRUE(r.all_landed);
  for (const auto& u : r.uavs) {
    EXPECT_TRUE(u.flight.finished) << u.id;
    EXPECT_LT(u.flight.landing_error_m, 0.5) << u.id;
    EXPECT_GT(u.frames, 50) << u.id;
    EXPECT_EQ(samples[u.id], static_cast<int>(u.flight.telemetry.size())) << "streamed as flown";
    EXPECT_EQ(u.flight.violation_count, 0u) << u.id;
  }
  EXPECT_EQ(late_steps, 0) << "steps in time order";
  EXPECT_NEAR(steps, r.sim_time_s / 0.5 + 1, 2);
  EXPECT_GT(footprints, 100);
  ASSERT_EQ(last.uavs.size(), 2u);
  EXPECT_DOUBLE_EQ(last.t_s, r.sim_time_s) << "the last step is the end";
  for (const auto& u : last.uavs) {
    EXPECT_TRUE(u.sample.on_ground) << u.id;
    EXPECT_TRUE(u.footprint.empty()) << u.id;
    EXPECT_EQ(u.violation_count, 0u);
  }
  EXPECT_GE(r.min_separation_m, 10.0);
  EXPECT_EQ(r.separation_violations, 0u);
  EXPECT_GT(r.coverage, 0.999);
  EXPECT_EQ(r.recall, 1.0) << "missed " << r.missed.size();
  EXPECT_GE(r.precision, 0.9) << r.false_positives << " false positives";
  EXPECT_LE(r.mean_error_m, 1.5);

  // Every confirmation reached the chart of the UAV whose map made it, as it happened.
  int raised = 0;
  for (int i = 0; i < 2; ++i) {
    std::istringstream in(traces[i].str());
    std::vector<double> at;
    for (std::string line; std::getline(in, line);) {
      const auto j = nlohmann::json::parse(line);
      if (j.contains("event") && j["event"] == "sar.body_confirmed") at.push_back(j["t"].get<double>());
    }
    EXPECT_EQ(static_cast<int>(at.size()), r.uavs[i].bodies_raised) << i;
    raised += static_cast<int>(at.size());
    size_t k = 0;
    for (const auto& e : r.events)
      if (e.uav == i && e.json.find("body_confirmed") != std::string::npos && k < at.size()) {
        EXPECT_NEAR(at[k++], e.t_s, 0.05) << "the chart sees the event at the next tick";
      }
  }
  EXPECT_GE(raised, 11);
  // The merged map: GeoJSON Points with the contract's properties.
  const auto geo = nlohmann::json::parse(r.saliency_geojson);
  ASSERT_FALSE(geo["features"].empty());
  for (const auto& f : geo["features"]) {
    EXPECT_EQ(f["geometry"]["type"], "Point");
    for (const char* k : {"certainty", "is_body", "first_seen_t", "uav"}) EXPECT_TRUE(f["properties"].contains(k)) << k;
  }
}
