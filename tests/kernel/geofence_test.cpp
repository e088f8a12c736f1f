// The geofence's zones: inclusion and exclusion polygons and circles, in containment (what the
// failsafe monitor checks every period) and in the analytic path check (what a command must pass).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include <unistd.h>

#include "kestrel/kernel/failsafe/failsafe.hpp"
#include "kestrel/kernel/failsafe/geofence.hpp"

using namespace kestrel::kernel;

namespace {
GeofenceZone square(double n0, double e0, double n1, double e1, bool inclusion) {
  return {inclusion, {{n0, e0}, {n1, e0}, {n1, e1}, {n0, e1}}, Eigen::Vector2d::Zero(), 0};
}
GeofenceZone disc(double n, double e, double r, bool inclusion) { return {inclusion, {}, {n, e}, r}; }
Eigen::Vector3d at(double n, double e, double up = 10) { return {n, e, -up}; }
}  // namespace

TEST(Geofence, ExclusionZonesAreHolesInTheInclusionZone) {
  Geofence f({square(-100, -100, 100, 100, true), square(20, 20, 40, 40, false), disc(-50, -50, 10, false)}, 120);
  EXPECT_TRUE(f.contains(at(0, 0)));
  EXPECT_FALSE(f.contains(at(30, 30)));    // in the exclusion square
  EXPECT_FALSE(f.contains(at(-52, -48)));  // in the exclusion circle
  EXPECT_TRUE(f.contains(at(-50, -61)));   // just outside it
  EXPECT_FALSE(f.contains(at(150, 0)));    // outside the inclusion zone
  EXPECT_FALSE(f.contains(at(0, 0, 121))); // above the ceiling
}

TEST(Geofence, OnlyExclusionZonesLeaveEverythingElseInside) {
  Geofence f({disc(0, 0, 30, false)}, 120);
  EXPECT_TRUE(f.contains(at(5000, -3000)));
  EXPECT_FALSE(f.contains(at(10, 10)));
  EXPECT_EQ(*f.check_path({at(-100, 0), at(100, 0)}), "geofence: leg 1 enters exclusion zone 0 at north -30.0 m, east 0.0 m");
  EXPECT_FALSE(f.check_path({at(-100, 31), at(100, 31)}).has_value());  // passes beside it
}

TEST(Geofence, APathThroughAnExclusionZoneIsRefusedAtItsEdge) {
  Geofence f({square(-100, -100, 100, 100, true), square(20, -10, 40, 10, false)}, 120);
  auto why = f.check_path({at(0, 0), at(60, 0)});
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, "geofence: leg 1 enters exclusion zone 1 at north 20.0 m, east 0.0 m");
  // Around it: fine. Starting inside it: refused at leg 0.
  EXPECT_FALSE(f.check_path({at(0, 0), at(0, 20), at(60, 20), at(60, 0)}).has_value());
  EXPECT_NE(f.check_path({at(30, 0), at(0, 0)})->find("leg 0"), std::string::npos);
  // Leaving the inclusion zone is still a leave.
  EXPECT_EQ(*f.check_path({at(0, 0), at(0, 150)}), "geofence: leg 1 leaves the fence at north 0.0 m, east 100.0 m");
}

TEST(Geofence, OverlappingInclusionZonesAreOneArea) {
  // Two squares overlapping in [50, 100] north, and a circle beyond the second.
  Geofence f({square(0, -20, 100, 20, true), square(50, -20, 200, 20, true), disc(250, 0, 60, true)}, 120);
  EXPECT_TRUE(f.contains(at(150, 0)));
  EXPECT_TRUE(f.contains(at(280, 0)));
  // From the first square through the second into the circle: inside all the way.
  EXPECT_FALSE(f.check_path({at(10, 0), at(280, 0)}).has_value());
  // Beside the squares (east 25) between the first and the circle: out.
  auto out = f.check_path({at(10, 0), at(150, 25)});
  ASSERT_TRUE(out.has_value());
  EXPECT_NE(out->find("leg 1 leaves the fence"), std::string::npos) << *out;
  EXPECT_FALSE(f.contains(at(150, 25)));
}

TEST(Geofence, CirclesAreRoundNotPolygons) {
  Geofence f = Geofence::circle(100, 120);
  // A 32-gon's edge midpoints (at 5.625°) are 0.5 m inside the circle; the circle holds 99.9 m there.
  const double a = 5.625 * std::numbers::pi / 180;
  EXPECT_TRUE(f.contains(at(99.9 * std::cos(a), 99.9 * std::sin(a))));
  EXPECT_FALSE(f.contains(at(101, 0)));
  EXPECT_EQ(*f.check_path({at(0, 0), at(0, 300)}), "geofence: leg 1 leaves the fence at north 0.0 m, east 100.0 m");
  // A chord between two inside points stays in.
  EXPECT_FALSE(f.check_path({at(-60, -60), at(60, 60), at(-60, 60)}).has_value());
}

TEST(Geofence, ZonesAreCheckedWhenBuilt) {
  EXPECT_THROW(Geofence({disc(0, 0, 0, true)}, 120), std::invalid_argument);
  EXPECT_THROW(Geofence({disc(0, 0, std::nan(""), false)}, 120), std::invalid_argument);
  EXPECT_THROW(Geofence({GeofenceZone{true, {{0, 0}, {1, 1}}, Eigen::Vector2d::Zero(), 0}}, 120), std::invalid_argument);
  std::vector<GeofenceZone> many(Geofence::kMaxZones + 1, disc(0, 0, 10, false));
  EXPECT_THROW(Geofence(many, 120), std::invalid_argument);
  // The vertex limit counts every zone.
  std::vector<Eigen::Vector2d> ring;
  for (int i = 0; i < 600; ++i) {
    const double a = 2 * std::numbers::pi * i / 600;
    ring.emplace_back(100 * std::cos(a), 100 * std::sin(a));
  }
  EXPECT_THROW(Geofence({GeofenceZone{true, ring, Eigen::Vector2d::Zero(), 0}, GeofenceZone{false, ring, Eigen::Vector2d::Zero(), 0}}, 120), std::invalid_argument);
  EXPECT_NO_THROW(Geofence({GeofenceZone{true, ring, Eigen::Vector2d::Zero(), 0}}, 120));
}

TEST(Geofence, TheMonitorRaisesABreachOnEnteringAnExclusionZone) {
  Geofence f({disc(50, 0, 10, false)}, 120);
  FailsafeMonitor m({}, &f);
  std::vector<std::string> events;
  FailsafeInputs in;
  in.airborne = true;
  for (double n = 0; n <= 60; n += 1) {
    in.t_s = n;
    in.pos_ned_m = at(n, 0);
    m.update(in, events);
  }
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0], "geofence.breach");
  ASSERT_EQ(m.history().size(), 1u);
  EXPECT_DOUBLE_EQ(m.history()[0].first, 40.0);  // the first period inside the 10 m circle around 50 m
}

TEST(Geofence, FenceFilesHoldExclusionZones) {
  const auto file = std::filesystem::temp_directory_path() / ("kestrel_fence_" + std::to_string(::getpid()) + ".json");
  const kestrel::gis::LocalFrame frame({58.4, 15.52, 0});
  auto write = [&](const std::string& text) { std::ofstream(file) << text; };
  // A square of about 220 m around home with a no-fly circle 50 m north (0.00045° of latitude).
  write(R"({"polygon": [[58.399, 15.518], [58.401, 15.518], [58.401, 15.522], [58.399, 15.522]],
            "exclusions": [{"center": [58.40045, 15.52], "radius_m": 10},
                           {"polygon": [[58.3995, 15.5205], [58.3995, 15.5210], [58.3998, 15.5210]]}],
            "max_alt_m": 80})");
  const Geofence f = Geofence::load(file, frame);
  ASSERT_EQ(f.zones().size(), 3u);
  EXPECT_TRUE(f.contains(at(0, 0)));
  EXPECT_FALSE(f.contains(at(50, 0)));   // in the circle
  EXPECT_TRUE(f.contains(at(65, 0)));
  EXPECT_EQ(f.max_alt_m(), 80);
  EXPECT_NE(f.check_path({at(0, 0), at(100, 0)})->find("enters exclusion zone 1"), std::string::npos);
  auto message = [&](const std::string& text) {
    write(text);
    try {
      Geofence::load(file, frame);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string square = R"("polygon": [[58.399, 15.518], [58.401, 15.518], [58.401, 15.522]])";
  EXPECT_NE(message("{" + square + R"(, "exclusions": [{"center": [58.4, 15.52]}]})").find("'exclusions' is a list of"),
            std::string::npos);
  EXPECT_NE(message("{" + square + R"(, "exclusions": [{"center": [95, 15.52], "radius_m": 5}]})").find("out of range"),
            std::string::npos);
  EXPECT_NE(message("{" + square + R"(, "zones": []})").find("unknown key 'zones'"), std::string::npos);
  std::filesystem::remove(file);
}
