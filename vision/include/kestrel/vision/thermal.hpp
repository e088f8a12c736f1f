// Thermal imagery. A radiometric camera (FLIR) stores raw 16-bit sensor counts S and the Planck
// constants of its calibration; the apparent temperature is T = B / ln(R1 / (R2 (S + O)) + F)
// (kelvin). With an emissivity E < 1 and a reflected apparent temperature T_refl the object's own
// radiance is (S - (1 - E) S_refl) / E, S_refl being T_refl's counts (the atmosphere is taken as
// transparent: FLIR's close-range default). `read_flir_radiometric` parses a FLIR radiometric JPEG
// itself: the APP1 "FLIR" segments hold an FFF container whose RawData record carries the counts
// (raw little-endian or a byte-swapped 16-bit PNG) and whose CameraInfo record carries the constants.
// Cameras without radiometry (HIT-UAV's) give relative 8-bit frames: brighter is warmer, no scale.
#pragma once

#include <filesystem>
#include <string>

#include <opencv2/core/mat.hpp>

namespace kestrel::vision {

struct PlanckConstants {
  double r1 = 0, r2 = 0, b = 0, f = 1, o = 0;
  double emissivity = 1.0;
  double reflected_c = 20.0;      // reflected apparent temperature, degrees C
  double atmospheric_c = 20.0;    // recorded, not used (transparent atmosphere)
  double object_distance_m = 1.0; // recorded, not used
};

/// Apparent temperature (emissivity 1, no reflection) of one raw count, degrees C; NaN when the
/// count is outside the calibration's domain.
double planck_celsius(double raw, const PlanckConstants& k);
/// The raw count of a temperature (inverse of planck_celsius).
double planck_raw(double celsius, const PlanckConstants& k);

/// Per-pixel temperatures (CV_32FC1, degrees C) from raw counts (CV_16UC1). `emissivity_corrected`
/// false: apparent temperatures (what the data README and most tools report); true: corrected for
/// k.emissivity and k.reflected_c.
cv::Mat raw_to_celsius(const cv::Mat& raw16, const PlanckConstants& k, bool emissivity_corrected = false);

struct RadiometricFrame {
  cv::Mat raw16;  // CV_16UC1 sensor counts
  PlanckConstants constants;
  std::string camera;  // empty when the file does not say
};

/// Parses a FLIR radiometric JPEG. Throws ImageError (image_io.hpp) naming the file when it has no
/// FLIR segments, the FFF container is damaged, or a record is missing or out of bounds.
RadiometricFrame read_flir_radiometric(const std::filesystem::path& path);
/// The same from the file's bytes in memory; `source` names it in errors.
RadiometricFrame parse_flir_radiometric(const std::string& bytes, const std::string& source);

/// A thermal frame as the detectors see it: always an 8-bit grey image; `celsius` too when the
/// camera is radiometric (then `grey8` is the min-max stretch of it).
struct ThermalFrame {
  cv::Mat grey8;    // CV_8UC1
  cv::Mat celsius;  // CV_32FC1 or empty
  bool radiometric() const { return !celsius.empty(); }
};

/// A FLIR radiometric JPEG -> radiometric frame; any other PNG/JPEG -> relative 8-bit frame (read
/// with read_image8: header-checked, 8-bit only).
ThermalFrame read_thermal(const std::filesystem::path& path);

}  // namespace kestrel::vision
