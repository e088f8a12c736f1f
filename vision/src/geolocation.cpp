// Pixel <-> world through the camera's pose (eq. 2.9-2.14) and the first-order error covariance.
#include "kestrel/vision/geolocation.hpp"

#include <array>
#include <cmath>
#include <numbers>

namespace kestrel::vision {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// A ground model raised by `offset_m` (for the ground-height term of the covariance).
class OffsetGround final : public gis::GroundModel {
 public:
  OffsetGround(const gis::GroundModel& base, double offset_m) : base_(base), offset_m_(offset_m) {}
  std::optional<double> height_m(double lat, double lon) const override {
    auto h = base_.height_m(lat, lon);
    if (h) *h += offset_m_;
    return h;
  }
  double ray_step_m() const override { return base_.ray_step_m(); }

 private:
  const gis::GroundModel& base_;
  double offset_m_;
};

}  // namespace

cv::Matx33d body_to_ned(double roll_deg, double pitch_deg, double yaw_deg) {
  const double r = roll_deg * kDeg, p = pitch_deg * kDeg, y = yaw_deg * kDeg;
  const cv::Matx33d rz(std::cos(y), -std::sin(y), 0, std::sin(y), std::cos(y), 0, 0, 0, 1);
  const cv::Matx33d ry(std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p));
  const cv::Matx33d rx(1, 0, 0, 0, std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r));
  return rz * ry * rx;
}

CameraPose camera_pose(const CameraModel& cam, const VehiclePose& vehicle, const PtuAngles& ptu) {
  const cv::Matx33d r_nb = body_to_ned(vehicle.roll_deg, vehicle.pitch_deg, vehicle.yaw_deg);
  const cv::Matx33d r_bp = ptu_to_body(ptu);
  const Mounting& m = cam.mounting();
  CameraPose pose;
  pose.camera_to_ned = r_nb * r_bp * m.camera_to_ptu;
  const cv::Vec3d lever_ned = r_nb * (m.ptu_pivot_body_m + r_bp * m.camera_offset_ptu_m);
  if (cv::norm(lever_ned) == 0) {
    pose.centre = vehicle.position;
  } else {
    pose.centre = gis::LocalFrame(vehicle.position).to_geodetic(gis::Ned{lever_ned[0], lever_ned[1], lever_ned[2]});
  }
  return pose;
}

cv::Vec3d ray_ned(const CameraModel& cam, const CameraPose& pose, cv::Point2d pixel) {
  return cv::normalize(pose.camera_to_ned * cam.ray(pixel));
}

std::optional<gis::LatLonAlt> geolocate(const CameraModel& cam, const CameraPose& pose, cv::Point2d pixel,
                                        const gis::GroundModel& ground, double max_range_m) {
  const cv::Vec3d d = ray_ned(cam, pose, pixel);
  if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2])) return std::nullopt;
  if (dynamic_cast<const gis::FlatGround*>(&ground) != nullptr) {
    // Eq. 2.12 with n = down: v_T = v_C + ((v_G - v_C) . n / (v_cam . n)) v_cam.
    const double h = *ground.height_m(pose.centre.lat_deg, pose.centre.lon_deg);
    const double depth = pose.centre.alt_m - h;
    if (depth < 0 || !(d[2] > 1e-9)) return std::nullopt;
    const double t = depth / d[2];
    if (t > max_range_m) return std::nullopt;
    gis::LatLonAlt p = gis::LocalFrame(pose.centre).to_geodetic(gis::Ned{t * d[0], t * d[1], t * d[2]});
    p.alt_m = h;
    return p;
  }
  return ground.intersect(pose.centre, gis::Ned{d[0], d[1], d[2]}, max_range_m);
}

std::optional<cv::Point2d> world_to_pixel(const CameraModel& cam, const CameraPose& pose, const gis::LatLonAlt& p) {
  const gis::Ned v = gis::LocalFrame(pose.centre).to_ned(p);
  const cv::Vec3d c = pose.camera_to_ned.t() * cv::Vec3d(v.n_m, v.e_m, v.d_m);
  cv::Point2d px;
  if (!cam.project(c, px)) return std::nullopt;
  return px;
}

std::optional<cv::Point2d> correspond(const CameraModel& from, const CameraPose& from_pose, cv::Point2d pixel,
                                      const CameraModel& to, const CameraPose& to_pose, const gis::GroundModel& ground) {
  auto p = geolocate(from, from_pose, pixel, ground);
  if (!p) return std::nullopt;
  return world_to_pixel(to, to_pose, *p);
}

std::optional<GeolocatedPoint> geolocate_with_covariance(const CameraModel& cam, const VehiclePose& vehicle,
                                                         const PtuAngles& ptu, cv::Point2d pixel,
                                                         const gis::GroundModel& ground, const GeolocationSigmas& s) {
  auto nominal = geolocate(cam, camera_pose(cam, vehicle, ptu), pixel, ground);
  if (!nominal) return std::nullopt;
  constexpr int kN = 14;
  const std::array<double, kN> sigma{s.north_m,  s.east_m,    s.down_m,       s.roll_deg,     s.pitch_deg,
                                     s.yaw_deg,  s.pan_deg,   s.tilt_deg,     s.focal_rel,    s.principal_px,
                                     s.principal_px, s.pixel_px, s.pixel_px, s.ground_m};
  const gis::LocalFrame at_point(*nominal);
  const gis::LocalFrame at_vehicle(vehicle.position);
  auto eval = [&](int i, double delta) -> std::optional<cv::Vec3d> {
    VehiclePose v = vehicle;
    PtuAngles a = ptu;
    CameraModel c = cam;
    cv::Point2d px = pixel;
    double dh = 0;
    switch (i) {
      case 0: v.position = at_vehicle.to_geodetic(gis::Ned{delta, 0, 0}); break;
      case 1: v.position = at_vehicle.to_geodetic(gis::Ned{0, delta, 0}); break;
      case 2: v.position = at_vehicle.to_geodetic(gis::Ned{0, 0, delta}); break;
      case 3: v.roll_deg += delta; break;
      case 4: v.pitch_deg += delta; break;
      case 5: v.yaw_deg += delta; break;
      case 6: a.pan_deg += delta; break;
      case 7: a.tilt_deg += delta; break;
      case 8: {
        cv::Matx33d k = cam.camera_matrix();
        k(0, 0) *= 1 + delta;
        k(1, 1) *= 1 + delta;
        c.set_intrinsics(k, cam.distortion());
        break;
      }
      case 9: case 10: {
        cv::Matx33d k = cam.camera_matrix();
        k(i - 9, 2) += delta;
        c.set_intrinsics(k, cam.distortion());
        break;
      }
      case 11: px.x += delta; break;
      case 12: px.y += delta; break;
      default: dh = delta; break;
    }
    std::optional<gis::LatLonAlt> p;
    if (dh != 0) {
      if (dynamic_cast<const gis::FlatGround*>(&ground) != nullptr) {
        gis::FlatGround g(*ground.height_m(0, 0) + dh);
        p = geolocate(c, camera_pose(c, v, a), px, g);
      } else {
        p = geolocate(c, camera_pose(c, v, a), px, OffsetGround(ground, dh));
      }
    } else {
      p = geolocate(c, camera_pose(c, v, a), px, ground);
    }
    if (!p) return std::nullopt;
    const gis::Ned n = at_point.to_ned(*p);
    return cv::Vec3d(n.n_m, n.e_m, n.d_m);
  };
  GeolocatedPoint out;
  out.position = *nominal;
  for (int i = 0; i < kN; ++i) {
    if (!(sigma[static_cast<size_t>(i)] > 0)) continue;
    // A step of one sigma: the slope over the range the errors actually take, which keeps the
    // linearisation honest where the ground is uneven or the ray grazes it.
    const double h = sigma[static_cast<size_t>(i)];
    auto plus = eval(i, h), minus = eval(i, -h);
    cv::Vec3d j;
    if (plus && minus) j = (*plus - *minus) / (2 * h);
    else if (plus) j = *plus / h;
    else if (minus) j = -*minus / h;
    else continue;
    const cv::Vec3d js = j * h;  // J_i * sigma_i
    out.cov_ned_m2 += js * js.t();
  }
  return out;
}

ErrorEllipse error_ellipse(const cv::Matx22d& c, double probability) {
  const double k2 = -2 * std::log(1 - probability);  // chi-square quantile with 2 degrees of freedom
  const double a = c(0, 0), b = c(0, 1), d = c(1, 1);
  const double mean = (a + d) / 2, diff = std::sqrt(std::max(0.0, (a - d) * (a - d) / 4 + b * b));
  ErrorEllipse e;
  e.semi_major_m = std::sqrt(k2 * std::max(0.0, mean + diff));
  e.semi_minor_m = std::sqrt(k2 * std::max(0.0, mean - diff));
  double bearing = 0.5 * std::atan2(2 * b, a - d) / kDeg;  // from north towards east
  if (bearing < 0) bearing += 180;
  e.bearing_deg = bearing;
  return e;
}

double mahalanobis2(const cv::Matx22d& c, double n, double e) {
  const double det = c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0);
  if (!(det > 0)) return std::numeric_limits<double>::infinity();
  return (c(1, 1) * n * n - 2 * c(0, 1) * n * e + c(0, 0) * e * e) / det;
}

}  // namespace kestrel::vision
