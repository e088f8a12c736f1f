// SUMO floating car data (FCD) for the synthetic traffic scenes: a bounded reader of SUMO's
// `--fcd-output` written with `--fcd-output.geo true` (a <timestep time="..."> per step holding
// <vehicle id x y angle speed [type] [length]/> with x = longitude, y = latitude in WGS84 degrees and
// angle clockwise from north) and the vehicles' states at any time by linear interpolation between
// steps. SUMO's position is a vehicle's front bumper; `FcdScene` gives the centre, half a length back.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace kestrel::vision {

struct FcdVehicle {
  std::string id, type;
  double lon_deg = 0, lat_deg = 0;
  double angle_deg = 0;   ///< heading, clockwise from north
  double speed_mps = 0;
  double length_m = -1;   ///< the `length` attribute when the file has it, else -1
};

struct FcdStep {
  double t_s = 0;
  std::vector<FcdVehicle> vehicles;
};

struct FcdLimits {
  std::size_t max_bytes = std::size_t{512} << 20;
  std::size_t max_steps = 2'000'000;
  std::size_t max_vehicles = 200'000;  ///< over all steps: distinct ids
  std::size_t max_rows = 50'000'000;   ///< vehicle rows over all steps
};

/// Parses FCD text. Steps must be in increasing time; a vehicle at most once per step; every number
/// finite, latitude in [-90, 90], longitude in [-180, 180]. Throws core::InputError naming `source`,
/// the line and what was expected.
std::vector<FcdStep> parse_fcd(std::string_view text, const std::string& source, const FcdLimits& limits = {});
/// Reads a file (at most limits.max_bytes) and parses it.
std::vector<FcdStep> read_fcd(const std::string& path, const FcdLimits& limits = {});

/// A vehicle's centre at one time.
struct VehicleState {
  std::string id;
  double lat_deg = 0, lon_deg = 0, heading_deg = 0, speed_mps = 0;
};

/// The vehicles of an FCD file by time. A vehicle exists from its first to its last step (it is not
/// extrapolated); between steps its front position and heading are interpolated linearly (the
/// heading along the shorter arc), then moved back along the heading by half its length (the file's
/// `length`, else `default_length_m`).
class FcdScene {
 public:
  explicit FcdScene(std::vector<FcdStep> steps, double default_length_m = 4.5);
  std::vector<VehicleState> at(double t_s) const;
  double begin_s() const { return steps_.empty() ? 0 : steps_.front().t_s; }
  double end_s() const { return steps_.empty() ? 0 : steps_.back().t_s; }
  const std::vector<FcdStep>& steps() const { return steps_; }

 private:
  std::vector<FcdStep> steps_;
  double default_length_m_;
  /// Per step: vehicle id -> its index in that step.
  std::vector<std::unordered_map<std::string, std::size_t>> index_;
};

}  // namespace kestrel::vision
