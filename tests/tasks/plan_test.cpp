// The QGroundControl plan reader, writer and path: every shared sample read, checked, written and
// re-read to the same model and bytes; the survey, structure-scan and waypoint samples turned into
// the paths they describe; bad plans refused naming the file, the item and what was expected.
#include "kestrel/tasks/plan.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "kestrel/tasks/coverage.hpp"
#include "kestrel/tasks/mission.hpp"
#include "kestrel/tasks/plan_build.hpp"
#include "kestrel/tasks/plan_flight.hpp"

namespace fs = std::filesystem;
using namespace kestrel::tasks;

namespace {

const fs::path kPlans = fs::path(KESTREL_SOURCE_DIR) / "../shared/data/plans";
const fs::path kData = fs::path(KESTREL_SOURCE_DIR) / "tests/tasks/data";

fs::path sample(const std::string& name) { return kPlans / ("mavsdk_qgroundcontrol_" + name + ".plan"); }

std::string refusal(const fs::path& file) {
  try {
    plan_flight(read_plan(file), file.string());
  } catch (const PlanError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Plan, EverySampleRoundTripsToTheSameModelAndBytes) {
  int n = 0;
  for (const auto& entry : fs::directory_iterator(kPlans)) {
    if (entry.path().extension() != ".plan") continue;
    ++n;
    SCOPED_TRACE(entry.path().string());
    const Plan a = read_plan(entry.path());
    const std::string text = plan_to_string(a);
    const Plan b = parse_plan(text, "written");
    EXPECT_TRUE(a == b);
    EXPECT_EQ(plan_to_string(b), text);
    const fs::path out = fs::path(testing::TempDir()) / entry.path().filename();
    write_plan(a, out);
    EXPECT_TRUE(read_plan(out) == a);
  }
  EXPECT_EQ(n, 3);
}

TEST(Plan, SurveySampleKeepsWhatQgcSaid) {
  const Plan p = read_plan(sample("sample_with_survey"));
  EXPECT_DOUBLE_EQ(p.planned_home.lat_deg, 47.39801775617688);
  EXPECT_DOUBLE_EQ(p.planned_home.alt_m, 483.4261075265049);
  ASSERT_EQ(p.items.size(), 2u);
  const auto& cam = std::get<SimpleItem>(p.items[0]);
  EXPECT_EQ(cam.command, mav_cmd::kSetCameraMode);
  EXPECT_FALSE(cam.params[2].has_value());
  const auto& s = std::get<SurveyItem>(p.items[1]);
  EXPECT_EQ(s.angle_deg, 90);
  EXPECT_EQ(s.turnaround_m, 10);
  EXPECT_EQ(s.camera.distance_to_surface_m, 50);
  EXPECT_EQ(s.camera.adjusted_footprint_side_m, 25);
  EXPECT_TRUE(s.camera.manual());
  EXPECT_EQ(s.polygon.size(), 4u);
  EXPECT_EQ(s.items.size(), 12u);
  EXPECT_EQ(s.visual_transect_points.size(), 8u);
}

TEST(Plan, SurveyIsFlownAlongQgcsTransectsAtItsHeightAndSpeed) {
  const Plan p = read_plan(sample("sample_with_survey"));
  const PlanFlight f = plan_flight(p, "survey");
  EXPECT_EQ(f.kind, "survey");
  EXPECT_EQ(f.path_enu_m.size(), 8u);  // the 8 waypoints of TransectStyleComplexItem.Items
  for (const auto& q : f.path_enu_m) EXPECT_DOUBLE_EQ(q.z(), 50);
  EXPECT_DOUBLE_EQ(f.takeoff_alt_m, 50);
  EXPECT_DOUBLE_EQ(f.speed_mps, 5);  // a quadrotor flies at hoverSpeed
  EXPECT_DOUBLE_EQ(f.line_spacing_m, 25);
  // Kestrel's own transects for the same survey: east-west (angle 90), 10 m past the polygon, no more
  // than 25 m apart, each as long as QGC's within the polygon's taper (its east/west edges differ 3 m).
  const auto& s = std::get<SurveyItem>(p.items[1]);
  TransectOptions o{s.angle_deg, s.turnaround_m, s.entry_location, s.fly_alternate_transects};
  const auto mine = plan_transects(f.survey_polygon_en, 25, o);
  ASSERT_GE(mine.size(), 4u);
  const double qgc_len = (f.path_enu_m[3] - f.path_enu_m[0]).head<2>().norm();
  double emin = INFINITY, emax = -INFINITY;
  for (const auto& v : f.survey_polygon_en) emin = std::min(emin, v.x()), emax = std::max(emax, v.x());
  for (size_t i = 0; i + 1 < mine.size(); i += 2) {
    EXPECT_NEAR(mine[i].y(), mine[i + 1].y(), 1e-9);  // east-west
    EXPECT_NEAR((mine[i + 1] - mine[i]).norm(), qgc_len, 4.0);
    EXPECT_GT(std::max(mine[i].x(), mine[i + 1].x()), emax - 3.5 + 10 - 1e-6);
    if (i + 2 < mine.size()) {
      EXPECT_LE(std::abs(mine[i + 2].y() - mine[i].y()), 25 + 1e-9);
    }
  }
}

TEST(Plan, WaypointSampleIsFlownAsWaypoints) {
  const PlanFlight f = plan_flight(read_plan(sample("sample")), "waypoints");
  EXPECT_EQ(f.kind, "waypoints");
  ASSERT_EQ(f.path_enu_m.size(), 3u);
  EXPECT_DOUBLE_EQ(f.takeoff_alt_m, 50);
  // The first waypoint (47.39777106, 8.5466122) is 75.8 m east of home and 2.3 m north; the second
  // 58.2 m north (WGS84 radii of curvature at 47.4 degrees).
  EXPECT_NEAR(f.path_enu_m[0].x(), 75.8, 0.3);
  EXPECT_NEAR(f.path_enu_m[0].y(), 2.26, 0.3);
  EXPECT_NEAR(f.path_enu_m[1].y(), 58.15, 0.3);
}

TEST(Plan, StructureScanOrbitsEachLayerAtTheFacadeDistance) {
  const Plan p = read_plan(sample("sample_with_structured_scan"));
  const auto& s = std::get<StructureScanItem>(p.items[1]);
  EXPECT_EQ(s.layer_alts_m(), (std::vector<double>{62.5, 87.5}));  // bottom 50 + 12.5, then 25 apart
  const PlanFlight f = plan_flight(p, "structure");
  EXPECT_EQ(f.kind, "structure");
  EXPECT_EQ(f.layer_alts_m, (std::vector<double>{87.5, 62.5}));  // StartFromTop
  int on_layer = 0;
  for (size_t i = 0; i < f.path_enu_m.size(); ++i) {
    const auto& q = f.path_enu_m[i];
    if (q.z() == 50) continue;  // entrance
    ++on_layer;
    const double d = distance_to_polygon_m(f.structure_en, q.head<2>());
    EXPECT_GE(d, 50 - 1e-6);   // corners mitred: d / cos(half the turn) from the corner
    EXPECT_LE(d, 2 * 50);
    // Each orbit leg runs parallel to its facade, 50 m out: its middle is 50 m from the building.
    if (i + 1 < f.path_enu_m.size() && f.path_enu_m[i + 1].z() == q.z())
      EXPECT_NEAR(distance_to_polygon_m(f.structure_en, (q.head<2>() + f.path_enu_m[i + 1].head<2>()) / 2), 50, 0.01);
  }
  EXPECT_EQ(on_layer, 2 * 5);  // four corners and back to the first, per layer
}

TEST(Plan, OffsetSquareKeepsEveryEdgeAtTheDistance) {
  const std::vector<Eigen::Vector2d> sq{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  const auto o = offset_polygon(sq, 5);
  ASSERT_EQ(o.size(), 4u);
  EXPECT_NEAR((o[0] - Eigen::Vector2d(-5, -5)).norm(), 0, 1e-9);
  EXPECT_NEAR((o[2] - Eigen::Vector2d(15, 15)).norm(), 0, 1e-9);
  std::vector<Eigen::Vector2d> cw(sq.rbegin(), sq.rend());
  EXPECT_NEAR((offset_polygon(cw, 5)[0] - Eigen::Vector2d(-5, 15)).norm(), 0, 1e-9);
}

TEST(Plan, FencesAndRallyPointsRoundTripAndAreChecked) {
  const Plan p = read_plan(kData / "fenced_waypoints.plan");
  ASSERT_EQ(p.fence_circles.size(), 2u);
  EXPECT_FALSE(p.fence_circles[1].inclusion);
  ASSERT_EQ(p.rally_points.size(), 1u);
  EXPECT_TRUE(parse_plan(plan_to_string(p), "x") == p);
  const PlanFlight f = plan_flight(p, "fenced");
  EXPECT_EQ(f.fence.size(), 2u);
  EXPECT_EQ(f.rally_en.size(), 1u);
  const std::string why = refusal(kData / "exclusion_crossed.plan");
  EXPECT_NE(why.find("exclusion_crossed.plan"), std::string::npos) << why;
  EXPECT_NE(why.find("enters exclusion zone 0"), std::string::npos) << why;
}

TEST(Plan, BadPlansNameTheFileTheItemAndWhatWasExpected) {
  struct Case {
    const char* file;
    const char* where;
    const char* expected;
  };
  const Case cases[] = {
      {"missing_polygon.plan", "mission.items[1]", "expected the key \"polygon\""},
      {"unknown_item.plan", "mission.items[3]", "unsupported command 177"},
      {"out_of_range_coordinates.plan", "mission.items[1].params[4..5]", "latitude in [-90, 90]"},
      {"nan_coordinates.plan", ":47:21:", "invalid JSON"},
      {"bad_json.plan", ":14:15:", "invalid JSON"},
  };
  try {  // a number beyond double's range: nlohmann's out_of_range, an input error like the others
    (void)parse_plan(R"({"fileType": "Plan", "version": 1e999})", "huge.plan");
    ADD_FAILURE() << "1e999 accepted";
  } catch (const PlanError& e) {
    EXPECT_NE(std::string(e.what()).find("huge.plan"), std::string::npos) << e.what();
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string why = refusal(kData / c.file);
    EXPECT_NE(why.find(c.file), std::string::npos) << why;
    EXPECT_NE(why.find(c.where), std::string::npos) << why;
    EXPECT_NE(why.find(c.expected), std::string::npos) << why;
  }
}

TEST(Plan, AreaPlanIsWrittenAsQgcSurveyAndFlownAsPlanned) {
  const Area area = default_area();
  SurveySettings st;
  st.alt_m = 40;
  st.line_spacing_m = 30;
  st.angle_deg = 0;
  st.turnaround_m = 5;
  const Plan p = plan_from_area(area, default_home(area), st);
  const Plan back = parse_plan(plan_to_string(p), "area.plan");
  EXPECT_TRUE(back == p);
  const PlanFlight f = plan_flight(back, "area.plan");
  EXPECT_EQ(f.kind, "survey");
  // 240.3 m east-west / 30 m -> 9 north-south transects, each 160 m + 2 x 5 m.
  ASSERT_EQ(f.path_enu_m.size(), 18u);
  EXPECT_NEAR((f.path_enu_m[1] - f.path_enu_m[0]).norm(), 170, 0.5);
  EXPECT_DOUBLE_EQ(f.takeoff_alt_m, 40);
  EXPECT_DOUBLE_EQ(f.speed_mps, 8);
  Plan higher = back;
  set_plan_altitude(higher, 60);
  for (const auto& q : plan_flight(higher, "x").path_enu_m) EXPECT_DOUBLE_EQ(q.z(), 60);
}
