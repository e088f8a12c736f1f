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
