// The UAV's pose from its LED cube in a ground robot's camera (see led_cube.hpp).
#include "kestrel/kernel/estimation/led_cube.hpp"

#include "kestrel/kernel/estimation/marker_nav.hpp"

#include <cmath>

#include <opencv2/calib3d.hpp>

namespace kestrel::kernel {

LedCube LedCube::cube(double side_m, const Eigen::Vector3d& centre) {
  LedCube c;
  const double h = side_m / 2;
  for (int i = 0; i < 8; ++i)
    c.leds_body_m.push_back(centre + Eigen::Vector3d((i & 1) ? h : -h, (i & 2) ? h : -h, (i & 4) ? h : -h));
  return c;
}

bool project_leds(const LedCube& cube, const Eigen::Vector3d& pos, const Eigen::Quaterniond& att,
                  const vision::CameraModel& cam, const CameraPoseWorld& camera, std::vector<Eigen::Vector2d>& px) {
  px.clear();
  const Eigen::Matrix3d r = att.toRotationMatrix();
  for (const auto& l : cube.leds_body_m) {
    const Eigen::Vector3d pc = camera.rot.transpose() * (pos + r * l - camera.pos_m);
    cv::Point2d q;
    if (pc.z() <= 0.05 || !cam.project(cv::Vec3d(pc.x(), pc.y(), pc.z()), q) || !cam.inside(q)) return false;
    px.emplace_back(q.x, q.y);
  }
  return true;
}

std::optional<PoseFix> locate_uav(const LedCube& cube, const std::vector<Eigen::Vector2d>& leds_px,
                                  const vision::CameraModel& cam, const CameraPoseWorld& camera, double t_s,
                                  const NavEstimate* predicted, double pixel_sigma, double max_reprojection_px) {
  if (leds_px.size() != cube.leds_body_m.size() || leds_px.size() < 4) return std::nullopt;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (size_t i = 0; i < leds_px.size(); ++i) {
    obj.emplace_back(cube.leds_body_m[i].x(), cube.leds_body_m[i].y(), cube.leds_body_m[i].z());
    img.emplace_back(leds_px[i].x(), leds_px[i].y());
  }
  // The body in the camera: p_cam = R_cb p_body + t_cb.
  cv::Vec3d rvec, tvec;
  bool guess = false;
  if (predicted) {
    const Eigen::Matrix3d r_cb = camera.rot.transpose() * predicted->att.toRotationMatrix();
    const Eigen::Vector3d t_cb = camera.rot.transpose() * (predicted->pos_ned_m - camera.pos_m);
    cv::Matx33d r;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r(i, j) = r_cb(i, j);
    cv::Rodrigues(r, rvec);
    tvec = {t_cb.x(), t_cb.y(), t_cb.z()};
    guess = true;
  }
  const cv::Mat k(cam.camera_matrix());
  if (!guess && !cv::solvePnP(obj, img, k, cam.distortion(), rvec, tvec, false, cv::SOLVEPNP_SQPNP)) return std::nullopt;
  cv::solvePnP(obj, img, k, cam.distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  cv::Matx33d rc;
  cv::Rodrigues(rvec, rc);
  Eigen::Matrix3d r_cb;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r_cb(i, j) = rc(i, j);
  PoseFix f;
  f.t_s = t_s;
  f.markers = static_cast<int>(obj.size());
  const Eigen::Matrix3d r_wb = camera.rot * r_cb;
  f.pos_m = camera.pos_m + camera.rot * Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  f.att = Eigen::Quaterniond(r_wb).normalized();

  // Reprojection check and covariance over (dp world, dth body).
  std::vector<Eigen::Vector2d> px;
  if (!project_leds(cube, f.pos_m, f.att, cam, camera, px)) return std::nullopt;
  double se = 0;
  for (size_t i = 0; i < px.size(); ++i) se += (px[i] - leds_px[i]).squaredNorm();
  if (std::sqrt(se / px.size()) > max_reprojection_px) return std::nullopt;
  const auto cov = pose_covariance(
      [&](const Eigen::Vector3d& dp, const Eigen::Vector3d& dth) {
        const Eigen::Matrix3d r = (dth.norm() > 0 ? f.att * Eigen::Quaterniond(Eigen::AngleAxisd(dth.norm(), dth.normalized())) : f.att).toRotationMatrix();
        Eigen::VectorXd out(2 * cube.leds_body_m.size());
        for (size_t i = 0; i < cube.leds_body_m.size(); ++i) {  // no image bounds: a derivative, not a view
          const Eigen::Vector3d pc = camera.rot.transpose() * (f.pos_m + dp + r * cube.leds_body_m[i] - camera.pos_m);
          cv::Point2d q;
          cam.project(cv::Vec3d(pc.x(), pc.y(), pc.z()), q);
          out.segment<2>(2 * static_cast<Eigen::Index>(i)) = Eigen::Vector2d(q.x, q.y);
        }
        return out;
      },
      pixel_sigma);
  if (!cov) return std::nullopt;
  f.cov = *cov;
  return f;
}

}  // namespace kestrel::kernel
