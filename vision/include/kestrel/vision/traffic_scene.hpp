// Traffic scenes for the synthetic sensors: the GIS roads baked into a Scene's ground and the vehicles
// of an FCD file (fcd.hpp) as car objects at any time — painted in a colour chosen from the vehicle id,
// with the warm engine of a running car (the thermal signature the tracker follows).
#pragma once

#include <cstdint>
#include <vector>

#include "kestrel/gis/geodesy.hpp"
#include "kestrel/vision/fcd.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::vision {

/// A scene around `centre` covering [-half_extent_m, half_extent_m] east and north, with every road
/// of `roads` (flat ground at centre.alt_m).
Scene traffic_scene(const gis::RoadNetwork& roads, const gis::LatLonAlt& centre, double half_extent_m, std::uint64_t seed = 1,
                    double ground_res_m = 0.1);

/// Car objects for `vehicles` in the frame of `scene` (its origin); engine at `engine_c`. Vehicles
/// outside the scene's extent are left out.
std::vector<SceneObject> vehicle_objects(const std::vector<VehicleState>& vehicles, const Scene& scene, double engine_c = 60);

/// The paint of a vehicle id (deterministic; saturated colours, never road grey).
cv::Vec3b vehicle_colour(const std::string& id);

}  // namespace kestrel::vision
