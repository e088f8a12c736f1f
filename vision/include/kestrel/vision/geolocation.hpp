// Geolocation of pixels (thesis 2.5.5): the camera's pose in the world from the vehicle's pose,
// attitude, the PTU angles and the camera's mounting (eq. 2.13); pixel -> ray -> ground, either
// flat ground in closed form (eq. 2.12) or an elevation grid by ray tracing (gis::GroundModel);
// world -> pixel; colour <-> thermal correspondence by geolocating in one camera and projecting into
// the other (eq. 2.14); and the first-order error covariance of a geolocated point from the
// uncertainties of pose, attitude, PTU, calibration, pixel and ground height (numeric Jacobian).
#pragma once

#include <optional>

#include <opencv2/core.hpp>

#include "kestrel/gis/elevation.hpp"
#include "kestrel/gis/geodesy.hpp"
#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

/// The vehicle's body pose: position (WGS84, metres above the ellipsoid) and attitude in degrees
/// (roll right-wing-down, pitch nose-up, yaw clockwise from north; Z-Y-X order).
struct VehiclePose {
  gis::LatLonAlt position;
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;
};

/// Rotation taking body-frame (forward-right-down) vectors into the local NED frame.
cv::Matx33d body_to_ned(double roll_deg, double pitch_deg, double yaw_deg);

/// A camera's optical centre and orientation in the world.
struct CameraPose {
  gis::LatLonAlt centre;
  cv::Matx33d camera_to_ned = cv::Matx33d::eye();  ///< at `centre`'s local NED frame
};

/// Eq. 2.13: P_heli * P_ptu * mounting, with the lever arms of the PTU pivot and the camera.
CameraPose camera_pose(const CameraModel& cam, const VehiclePose& vehicle, const PtuAngles& ptu);

/// The ray through `pixel` in the NED frame at the camera centre (unit length).
cv::Vec3d ray_ned(const CameraModel& cam, const CameraPose& pose, cv::Point2d pixel);

/// The ground point seen at `pixel`; nullopt when the ray does not reach the ground. On gis::FlatGround
/// the intersection is eq. 2.12 in closed form; on other models gis's ray tracing.
std::optional<gis::LatLonAlt> geolocate(const CameraModel& cam, const CameraPose& pose, cv::Point2d pixel,
                                        const gis::GroundModel& ground, double max_range_m = 5000);

/// Eq. 2.9: the pixel where a world point appears (possibly outside the image: check cam.inside());
/// nullopt when it is behind the camera.
std::optional<cv::Point2d> world_to_pixel(const CameraModel& cam, const CameraPose& pose, const gis::LatLonAlt& p);

/// Eq. 2.14: the pixel of camera `to` that sees what `from` sees at `pixel`, through the ground.
std::optional<cv::Point2d> correspond(const CameraModel& from, const CameraPose& from_pose, cv::Point2d pixel,
                                      const CameraModel& to, const CameraPose& to_pose, const gis::GroundModel& ground);

/// One-sigma uncertainties of everything a geolocation depends on.
struct GeolocationSigmas {
  double north_m = 0, east_m = 0, down_m = 0;         ///< vehicle position
  double roll_deg = 0, pitch_deg = 0, yaw_deg = 0;    ///< attitude
  double pan_deg = 0, tilt_deg = 0;                   ///< PTU angle readings
  double focal_rel = 0;                               ///< fx, fy relative error (calibration)
  double principal_px = 0;                            ///< cx, cy (calibration)
  double pixel_px = 0;                                ///< the detection's pixel
  double ground_m = 0;                                ///< ground height
};

/// A geolocated point with its error covariance in its own local NED frame (m^2).
struct GeolocatedPoint {
  gis::LatLonAlt position;
  cv::Matx33d cov_ned_m2 = cv::Matx33d::zeros();
  cv::Matx22d cov_ne_m2() const { return {cov_ned_m2(0, 0), cov_ned_m2(0, 1), cov_ned_m2(1, 0), cov_ned_m2(1, 1)}; }
};

/// Geolocation plus its first-order covariance J diag(sigma^2) J^T, J by central differences over
/// the parameters of GeolocationSigmas (those with sigma 0 are skipped). nullopt when the nominal
/// ray misses the ground.
std::optional<GeolocatedPoint> geolocate_with_covariance(const CameraModel& cam, const VehiclePose& vehicle,
                                                         const PtuAngles& ptu, cv::Point2d pixel,
                                                         const gis::GroundModel& ground, const GeolocationSigmas& sigmas);

/// An error ellipse on the ground: semi-axes in metres, the major axis's bearing clockwise from north.
struct ErrorEllipse {
  double semi_major_m = 0, semi_minor_m = 0, bearing_deg = 0;
};
/// The ellipse holding `probability` of a 2-D Gaussian with covariance `cov_ne` (north, east).
ErrorEllipse error_ellipse(const cv::Matx22d& cov_ne, double probability = 0.95);
/// Squared Mahalanobis distance of a (north, east) error under `cov_ne`.
double mahalanobis2(const cv::Matx22d& cov_ne, double north_m, double east_m);

}  // namespace kestrel::vision
