// People and vehicle detections in thermal frames, the common interface of the detectors, and the
// per-frame metadata they may use (altitude and camera tilt, from `--meta META.csv`).
// Classes follow the `kestrel vision detect` contract: person, car, bicycle, vehicle (any other
// vehicle). Boxes are inclusive pixel coordinates of the frame the detector was given.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "kestrel/vision/thermal.hpp"

namespace kestrel::vision {

enum class ObjectClass { kPerson, kCar, kBicycle, kVehicle };
const char* class_name(ObjectClass c);

struct Box {
  int xmin = 0, ymin = 0, xmax = 0, ymax = 0;  // inclusive
  int width() const { return xmax - xmin + 1; }
  int height() const { return ymax - ymin + 1; }
};

/// Intersection over union of two inclusive boxes, in [0, 1].
double iou(const Box& a, const Box& b);

struct Detection {
  ObjectClass cls = ObjectClass::kPerson;
  Box box;
  double score = 0;  // the detector's score; a calibrated probability for the learned detector
};

/// What is known about how a frame was taken.
struct FrameMeta {
  double altitude_m = 0;  // above the ground
  double tilt_deg = 90;   // camera angle from the horizontal; 90 = straight down
  int line = 0;           // the META.csv line it came from (0: not from a file)
};

/// A detector. `meta` may be absent (no --meta, or no row for the frame); `colour` is the
/// corresponding colour frame when the platform has one (empty otherwise).
class Detector {
 public:
  virtual ~Detector() = default;
  virtual std::string name() const = 0;
  virtual std::vector<Detection> detect(const ThermalFrame& frame, const std::optional<FrameMeta>& meta,
                                        const cv::Mat& colour) = 0;
};

/// META.csv: a header with columns image, altitude_m, tilt_deg (any order, extra columns ignored),
/// one row per image, keyed by the image's file name. Throws core::InputError naming file, line and
/// column for a malformed row, a repeated image, or an altitude/tilt out of range (0 < altitude,
/// 0 < tilt <= 90).
std::map<std::string, FrameMeta> read_meta_csv(const std::filesystem::path& path);

}  // namespace kestrel::vision
