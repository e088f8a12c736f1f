// The SUMO FCD reader: geo output parsed, states interpolated between steps and moved from the front
// bumper to the centre; bad files name the line and what was expected; traffic scene objects.
#include <gtest/gtest.h>

#include <cmath>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/fcd.hpp"
#include "kestrel/vision/traffic_scene.hpp"

namespace kestrel::vision {
namespace {

const char* kFcd = R"(<?xml version="1.0" encoding="UTF-8"?>
<fcd-export xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
    <timestep time="0.00">
        <vehicle id="a" x="15.62000000" y="58.41000000" angle="90.00" type="car" speed="10.00" pos="5.10" lane="WE_0" slope="0.00"/>
        <vehicle id="b" x="15.62100000" y="58.41000000" angle="350.00" type="car" speed="0.00" pos="5.10" lane="WE_0" slope="0.00"/>
    </timestep>
    <timestep time="0.10">
        <vehicle id="a" x="15.62002000" y="58.41000000" angle="90.00" type="car" speed="12.00" pos="6.10" lane="WE_0" slope="0.00"/>
        <vehicle id="b" x="15.62100000" y="58.41000000" angle="10.00" type="car" speed="0.00" pos="5.10" lane="WE_0" slope="0.00"/>
    </timestep>
    <timestep time="0.20">
        <vehicle id="b" x="15.62100000" y="58.41000000" angle="10.00" type="car" speed="0.00" pos="5.10" lane="WE_0" slope="0.00"/>
    </timestep>
</fcd-export>
)";

TEST(Fcd, ParsesAndInterpolatesCentres) {
  const auto steps = parse_fcd(kFcd, "t.xml");
  ASSERT_EQ(steps.size(), 3u);
  EXPECT_EQ(steps[0].vehicles.size(), 2u);
  EXPECT_DOUBLE_EQ(steps[1].vehicles[0].lon_deg, 15.62002);
  const FcdScene scene(steps, 4.0);
  const auto mid = scene.at(0.05);
  ASSERT_EQ(mid.size(), 2u);
  EXPECT_EQ(mid[0].id, "a");
  EXPECT_NEAR(mid[0].speed_mps, 11, 1e-9);
  EXPECT_NEAR(mid[0].heading_deg, 90, 1e-9);
  // Front at lon 15.62001, centre 2 m west of it.
  const double m_per_deg_lon = 111132.0 * std::cos(58.41 * M_PI / 180);
  EXPECT_NEAR((mid[0].lon_deg - 15.62001) * m_per_deg_lon, -2.0, 0.01);
  EXPECT_NEAR(mid[0].lat_deg, 58.41, 1e-9);
  EXPECT_NEAR(mid[1].heading_deg, 0, 1e-9) << "350 -> 10 along the shorter arc";
  const auto late = scene.at(0.15);
  ASSERT_EQ(late.size(), 1u) << "a is gone after its last step";
  EXPECT_EQ(late[0].id, "b");
  EXPECT_TRUE(scene.at(0.3).empty());
}

void expect_error(const std::string& text, int line, const std::string& words) {
  try {
    parse_fcd(text, "bad.xml");
    FAIL() << "accepted: " << text;
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, "bad.xml");
    EXPECT_EQ(e.line, line) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

TEST(Fcd, BadFilesNameTheLine) {
  expect_error("<fcd-export>\n<timestep time=\"0\">\n<vehicle id=\"a\" x=\"1\" y=\"2\"/>\n</timestep></fcd-export>", 3,
               "without attribute angle");
  expect_error("<fcd-export>\n<timestep time=\"0\">\n<vehicle id=\"a\" x=\"4000\" y=\"2\" angle=\"0\"/>\n</timestep></fcd-export>", 3,
               "--fcd-output.geo true");
  expect_error("<fcd-export>\n<timestep time=\"1\"/>\n<timestep time=\"1\"/></fcd-export>", 3, "not after the previous");
  expect_error("<fcd-export>\n<timestep time=\"x1\"/></fcd-export>", 2, "finite number");
  expect_error("<fcd-export>\n<timestep time=\"0\">\n<vehicle id=\"a\" x=\"1\" y=\"2\" angle=\"0\"/>\n<vehicle id=\"a\" x=\"1\" y=\"2\" angle=\"0\"/>\n</timestep></fcd-export>",
               4, "twice");
  expect_error("<fcd-export>\n<timestep time=\"0\">\n<vehicle", 3, "not well-formed");
  expect_error("<routes/>", 0, "<fcd-export>");
  FcdLimits small;
  small.max_steps = 1;
  EXPECT_THROW(parse_fcd("<fcd-export><timestep time=\"0\"/><timestep time=\"1\"/></fcd-export>", "x", small), core::InputError);
  EXPECT_THROW(read_fcd("/nonexistent/fcd.xml"), core::InputError);
}

TEST(Fcd, VehicleObjectsAreCarsInTheSceneFrame) {
  Scene s;
  s.origin = {58.41, 15.62, 0};
  s.half_extent_m = 100;
  const auto objs = vehicle_objects({{"a", 58.41, 15.62, 45, 10}, {"far", 58.42, 15.62, 0, 0}}, s, 70);
  ASSERT_EQ(objs.size(), 1u) << "the vehicle 1.1 km north is outside the scene";
  EXPECT_EQ(objs[0].kind, ObjectKind::Car);
  EXPECT_NEAR(objs[0].e_m, 0, 1e-6);
  EXPECT_DOUBLE_EQ(objs[0].temperature_c, 70);
  EXPECT_EQ(objs[0].colour_bgr, vehicle_colour("a"));
  EXPECT_EQ(vehicle_colour("a"), vehicle_colour(std::string("a")));
}

}  // namespace
}  // namespace kestrel::vision
