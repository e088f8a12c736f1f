// A search-and-rescue scene (issue 15's SCENE.json): where the people (or dummies) lie, the warm
// things that are not people, the landing pads the UAVs fly from (UAV i takes off from and lands on
// pad i), the ground's texture seed, the wind and the sensor noise. Read strictly: every key is
// known, every number finite, every kind one of the listed; errors are core::InputError naming the
// file, the item (`bodies[3].lat`) and what was expected. `to_render_scene` turns it into the
// synthetic sensors' scene (vision/render.hpp); `random_sar_scene` makes the seeded scenes of the
// figures and the built-in default.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kestrel/gis/geodesy.hpp"

namespace kestrel::vision {
struct Scene;
}

namespace kestrel::tasks {

struct SarBody {
  double lat_deg = 0, lon_deg = 0;
  double heading_deg = 0;
  bool dummy = false;           ///< "kind": "dummy" (else "person")
  double temperature_c = 34;
  bool standing = false;        ///< "pose": "standing" (else "lying")
};

struct SarDistractor {
  bool car = true;              ///< "kind": "car" (else "warm_patch")
  double lat_deg = 0, lon_deg = 0;
  double heading_deg = 0;
  double length_m = 4.5, width_m = 1.8;  ///< "size_m": [length, width]
  double temperature_c = 65;    ///< engine (car), surface (patch)
};

struct SarPad {
  int uav = 0;
  double lat_deg = 0, lon_deg = 0;
  int marker_id = 0;
  double size_m = 2.0;
};

struct SarScene {
  gis::LatLonAlt origin;
  std::vector<SarBody> bodies;
  std::vector<SarDistractor> distractors;
  std::vector<SarPad> pads;           ///< sorted by `uav`
  std::string ground_texture = "grass";
  std::uint64_t ground_seed = 1;
  double wind_speed_mps = 0, wind_dir_deg = 0;  ///< direction the wind blows from, clockwise from north
  bool thesis_noise = true;           ///< "noise": "thesis" (else "none")
  std::string source = "<built-in>";  ///< the file it came from, for messages
};

/// Reads SCENE.json. Throws core::InputError (file, item, what was expected).
SarScene read_sar_scene(const std::string& path);
SarScene parse_sar_scene(const std::string& text, const std::string& source);
/// The scene as JSON text in the contract's format (reads back to the same scene).
std::string sar_scene_json(const SarScene& scene);

/// The pad of UAV `uav` (0-based); throws core::InputError naming the scene when there is none.
const SarPad& pad_of(const SarScene& scene, int uav);

/// The synthetic sensors' scene: the same objects in the ENU frame of `scene.origin` (bodies as
/// people or dummies, cars, warm patches, pads with their markers), ground baked over
/// [-half_extent_m, half_extent_m]^2.
vision::Scene to_render_scene(const SarScene& scene, double half_extent_m);

/// Options of a random scene (the figures' and the built-in default's).
struct RandomSceneOptions {
  int bodies = 11;
  int min_distractors = 3, max_distractors = 6;
  double width_m = 240, height_m = 160;  ///< the area, centred on the origin
  int uavs = 2;                          ///< pads 40 m south of the area, 30 m apart
  double standing_fraction = 0.2;
  bool thesis_noise = true;
};
/// A seeded scene: bodies and distractors at least 8 m apart, 6 m inside the area, near Linköping;
/// wind 0-4 m/s from any direction.
SarScene random_sar_scene(std::uint64_t seed, const RandomSceneOptions& options = {});

}  // namespace kestrel::tasks
