// GPS-free indoor flight on a marker map (thesis 3.5): a simulated quadrotor takes off, flies a square
// of waypoints at 1.5 m and lands, flown by the vision-aided flight stack (vision_flight_stack.hpp) on
// the error-state EKF fusing its IMU with the poses a downward camera gives — the renderer's frames
// (blur, sensor noise) through the marker detector. The estimate is compared with the simulator's
// truth over the whole flight: the figures of docs/MARKERS.md.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>

#include "kestrel/kernel/control_modes.hpp"
#include "kestrel/kernel/sim/marker_camera.hpp"
#include "kestrel/kernel/sim/simulated_vehicle.hpp"
#include "kestrel/kernel/vision_flight_stack.hpp"

using namespace kestrel;
using namespace kestrel::kernel;

namespace {

/// 6 x 6 markers (DICT_4X4_50 ids 0..35) of 25 cm on a 1 m grid, turned every which way, and a
/// small one (8 cm, id 49) on the take-off and landing spot, seen from the ground up.
MarkerMapById floor_map() {
  MarkerMapById map;
  int id = 0;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j, ++id) map[id] = floor_marker(id, 0.25, i - 2.5, j - 2.5, 0.9 * id, 0.02);
  map[49] = floor_marker(49, 0.08, 0, 0, 0, 0.02);
  return map;
}

/// The downward camera, 15 cm above the skids.
vision::CameraModel down_camera() {
  auto cam = vision::CameraModel::from_fov("down", {640, 480}, 70);
  vision::Mounting m;
  m.ptu_pivot_body_m = {0, 0, -0.15};
  cam.set_mounting(m);
  return cam;
}

struct FlightFigures {
  double pos_rmse_m = 0, att_rmse_deg = 0, max_pos_err_m = 0, landing_error_m = 0;
  int frames = 0, fixes = 0, rejected = 0;
  bool landed = false;
};

FlightFigures fly(uint64_t seed, bool rendered) {
  sim::VehicleParams vp = sim::quadrotor_params();
  vp.seed = seed;
  sim::SimulatedVehicle airframe(vp, gis::LatLonAlt{58.39, 15.57, 100}, "indoor");
  const auto map = floor_map();
  const auto cam = down_camera();
  const vision::PtuAngles down{0, 90};
  sim::RenderedMarkerPoses rendered_src(airframe.body(), map, airframe.home(), cam, down, 20, seed);
  sim::ProjectedMarkerPoses projected_src(airframe.body(), map, cam, down, 20, 0.3, seed);
  PoseFixSource& src = rendered ? static_cast<PoseFixSource&>(rendered_src) : projected_src;
  EskfParams ep = sim::eskf_params_for(vp.sensors);
  ep.init_pos_sigma_m = 0.05;  // placed on its take-off spot, known to a few centimetres
  ep.init_att_sigma_rad = 0.05;
  PoseFix start;  // the take-off spot: the map's origin, facing north
  VisionFlightStack stack(airframe, src, sim::flight_stack_params(vp).controller, ep, start);

  ControlGains g;
  g.arrive_radius_m = 0.1;
  g.arrive_speed_mps = 0.15;
  g.final_descent_alt_m = 0.8;
  g.final_descent_rate_mps = 0.3;
  g.descent_rate_mps = 0.5;
  g.climb_rate_mps = 0.8;
  const std::vector<Eigen::Vector3d> wps{{1.5, 0, -1.5}, {1.5, 1.5, -1.5}, {-1.0, 1.5, -1.8}, {-1.0, -1.0, -1.5}, {0, 0, -1.5}};
  std::vector<std::function<std::unique_ptr<ControlMode>()>> plan;
  plan.push_back([&] { return make_takeoff(stack.state(), 1.5, g); });
  for (const auto& w : wps) plan.push_back([&g, w] { return make_goto(w, 0.6, g); });
  plan.push_back([&g] { return make_land(Eigen::Vector2d::Zero(), g); });

  FlightFigures out;
  double se_p = 0, se_a = 0;
  int n = 0;
  size_t step = 0;
  auto mode = plan[0]();
  const double dt = 0.01;
  bool airborne = false;
  for (double t = 0; t < 120 && step < plan.size(); t += dt) {
    Setpoint sp;
    const ModeStatus st = mode->update(stack.state(), dt, sp);
    if (st == ModeStatus::kDone && ++step < plan.size()) mode = plan[step]();
    stack.send(sp);
    stack.advance(dt);
    const auto& truth = airframe.body().state();
    airborne = airborne || !truth.on_ground;
    if (airborne && !truth.on_ground) {
      const double ep_m = (stack.filter().estimate().pos_ned_m - truth.pos_ned_m).norm();
      const double ea = Eigen::AngleAxisd(stack.filter().estimate().att.conjugate() * truth.att).angle();
      se_p += ep_m * ep_m;
      se_a += ea * ea;
      out.max_pos_err_m = std::max(out.max_pos_err_m, ep_m);
      ++n;
    }
  }
  const auto& truth = airframe.body().state();
  out.landed = step >= plan.size() && truth.on_ground;
  out.landing_error_m = truth.pos_ned_m.head<2>().norm();
  out.pos_rmse_m = std::sqrt(se_p / std::max(n, 1));
  out.att_rmse_deg = std::sqrt(se_a / std::max(n, 1)) * 180 / std::numbers::pi;
  out.frames = rendered ? rendered_src.frames() : projected_src.frames();
  out.fixes = rendered ? rendered_src.fixes() : projected_src.fixes();
  out.rejected = stack.filter().rejected();
  std::printf("seed %llu %s: position RMSE %.4f m (max %.4f), attitude RMSE %.3f deg, %d frames, %d fixes, %d gated, landed %d at %.3f m\n",
              static_cast<unsigned long long>(seed), rendered ? "rendered" : "projected", out.pos_rmse_m,
              out.max_pos_err_m, out.att_rmse_deg, out.frames, out.fixes, out.rejected, out.landed, out.landing_error_m);
  return out;
}

}  // namespace

TEST(MarkerFlight, RenderedFramesTakeOffFlyWaypointsAndLandWithinACentimetre) {
  for (uint64_t seed : {1u, 2u, 3u}) {
    const auto f = fly(seed, true);
    EXPECT_TRUE(f.landed) << "seed " << seed;
    EXPECT_LE(f.pos_rmse_m, 0.01) << "seed " << seed;
    EXPECT_LE(f.att_rmse_deg, 0.5) << "seed " << seed;
    EXPECT_GT(f.fixes, f.frames / 2) << "seed " << seed;
    EXPECT_LT(f.landing_error_m, 0.1) << "seed " << seed;
  }
}

TEST(MarkerFlight, ProjectedCornersFlyTheSameMission) {
  for (uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    const auto f = fly(seed, false);
    EXPECT_TRUE(f.landed) << "seed " << seed;
    EXPECT_LE(f.pos_rmse_m, 0.01) << "seed " << seed;
    EXPECT_LE(f.att_rmse_deg, 0.5) << "seed " << seed;
  }
}
