// The rendered test bench of the vehicle tracker tests: a straight east-west 2+2-lane road through the
// centre, one or more UAVs hovering at 80 m with their colour and thermal cameras nadir, cars driving
// along the road (constant speed; a lane change may be a jump from one lane to the next, as SUMO makes it).
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "kestrel/gis/road_network_builder.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/tracker.hpp"

namespace kestrel::vision::test {

inline const gis::LatLonAlt kCentre{58.4108, 15.6214, 50.0};

struct Car {
  double e0_m, n_m, speed_mps;
  cv::Vec3b colour;
  double lane_change_s = -1, n_after_m = 0;  ///< from this time in the lane at n_after_m
  double e_at(double t) const { return e0_m + speed_mps * t; }
  double n_at(double t) const { return lane_change_s >= 0 && t >= lane_change_s ? n_after_m : n_m; }
};

/// A UAV of the rig: where it hovers (east, north of the centre) and the error of the pose it believes.
struct RigUav {
  double e_m = 0, n_m = 0;
  double believed_e_m = 0, believed_n_m = 0, believed_yaw_deg = 0;
};

struct Rig {
  gis::RoadNetwork roads;
  CameraModel thermal = CameraModel::from_fov("thermal", {640, 480}, 90);
  CameraModel colour = CameraModel::from_fov("colour", {640, 480}, 90);
  std::unique_ptr<Renderer> renderer;
  std::vector<RigUav> uavs;
  std::vector<int> th, co;
  gis::LocalFrame frame{kCentre};

  explicit Rig(std::vector<RigUav> at = {RigUav{}}) : uavs(std::move(at)) {
    double half = 160;  // the scene: 100 m beyond the farthest UAV, at least 160 m
    for (const auto& u : uavs) half = std::max({half, std::abs(u.e_m) + 100, std::abs(u.n_m) + 100});
    gis::RoadNetworkBuilder b;
    gis::RawRoad r;
    r.id = "main";
    r.width_m = 12.8;
    r.lanes_forward = r.lanes_backward = 2;
    r.points = {frame.to_geodetic(gis::Enu{10 - half, 0, 0}), frame.to_geodetic(gis::Enu{half - 10, 0, 0})};
    b.add_road(r);
    gis::ImportReport report;
    roads = std::move(b).build(report);
    Scene s;
    s.origin = kCentre;
    s.seed = 3;
    s.half_extent_m = half;
    s.ground_res_m = 0.1;
    s.add_roads(roads);
    renderer = std::make_unique<Renderer>(s);
    for (size_t i = 0; i < uavs.size(); ++i) {
      th.push_back(renderer->add_camera(thermal, Band::Thermal));
      co.push_back(renderer->add_camera(colour, Band::Colour));
    }
  }

  VehiclePose pose_at(double e_m, double n_m) const {
    gis::LatLonAlt p = frame.to_geodetic(gis::Enu{e_m, n_m, 0});
    p.alt_m = kCentre.alt_m + 80;
    return {p, 0, 0, 0};
  }

  /// One view per UAV (the pose it believes), the cars at time t.
  std::vector<TrackerView> frames(double t, const std::vector<Car>& cars, const std::vector<SceneObject>& extra = {}) {
    std::vector<SceneObject> objects = extra;
    for (const auto& c : cars) {
      SceneObject o;
      o.kind = ObjectKind::Car;
      o.e_m = c.e_at(t);
      o.n_m = c.n_at(t);
      o.heading_deg = c.speed_mps >= 0 ? 90 : 270;
      o.temperature_c = 60;
      o.colour_bgr = c.colour;
      objects.push_back(o);
    }
    renderer->set_objects(objects);
    std::vector<TrackerView> out;
    for (size_t i = 0; i < uavs.size(); ++i) {
      const RigUav& u = uavs[i];
      TrackerView v;
      v.thermal_camera = &thermal;
      v.colour_camera = &colour;
      const VehiclePose truth = pose_at(u.e_m, u.n_m);
      renderer->render(th[i], truth, {}, t, v.thermal);
      renderer->render(co[i], truth, {}, t, v.colour);
      v.vehicle = pose_at(u.e_m + u.believed_e_m, u.n_m + u.believed_n_m);
      v.vehicle.yaw_deg = u.believed_yaw_deg;
      out.push_back(v);
    }
    return out;
  }

  TrackerConfig config() const {
    TrackerConfig c;
    c.ground_alt_m = kCentre.alt_m;
    c.sigmas.pixel_px = 1;
    c.sigmas.yaw_deg = 0.5;
    return c;
  }

  cv::Point2d en(const gis::LatLonAlt& p) const {
    const auto e = frame.to_enu(p);
    return {e.e_m, e.n_m};
  }
};

}  // namespace kestrel::vision::test
