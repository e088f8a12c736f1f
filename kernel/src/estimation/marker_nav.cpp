// Marker map, camera mount and the pose of the body from the markers in view (see marker_nav.hpp).
#include "kestrel/kernel/estimation/marker_nav.hpp"

#include <cmath>
#include <limits>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>

namespace kestrel::kernel {

namespace {

Eigen::Matrix3d to_eigen(const cv::Matx33d& m) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = m(i, j);
  return r;
}

/// A camera pose in the world (camera-to-world rotation, centre).
struct CamPose {
  Eigen::Matrix3d rot;
  Eigen::Vector3d pos;
};

CamPose camera_of_body(const CameraMount& mount, const Eigen::Vector3d& p, const Eigen::Matrix3d& r_wb) {
  return {r_wb * mount.rot_body_cam, p + r_wb * mount.pos_body_m};
}
void body_of_camera(const CameraMount& mount, const CamPose& c, Eigen::Vector3d& p, Eigen::Matrix3d& r_wb) {
  r_wb = c.rot * mount.rot_body_cam.transpose();
  p = c.pos - r_wb * mount.pos_body_m;
}

bool project(const vision::CameraModel& cam, const CamPose& c, const Eigen::Vector3d& w, Eigen::Vector2d& px) {
  const Eigen::Vector3d pc = c.rot.transpose() * (w - c.pos);
  if (pc.z() <= 1e-6) return false;
  cv::Point2d q;
  if (!cam.project(cv::Vec3d(pc.x(), pc.y(), pc.z()), q)) return false;
  px = {q.x, q.y};
  return true;
}

/// Camera pose from OpenCV's world-to-camera (rvec, tvec) — with "world" the frame the points were in.
CamPose from_rt(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  cv::Matx33d r;
  cv::Rodrigues(rvec, r);
  const Eigen::Matrix3d r_cw = to_eigen(r);
  CamPose c;
  c.rot = r_cw.transpose();
  c.pos = -c.rot * Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return c;
}
void to_rt(const CamPose& c, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  const Eigen::Matrix3d r_cw = c.rot.transpose();
  cv::Matx33d r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = r_cw(i, j);
  cv::Rodrigues(r, rvec);
  const Eigen::Vector3d t = -r_cw * c.pos;
  tvec = {t.x(), t.y(), t.z()};
}

double polygon_area(const std::array<Eigen::Vector2d, 4>& c) {
  double a = 0;
  for (int i = 0; i < 4; ++i) a += c[i].x() * c[(i + 1) % 4].y() - c[(i + 1) % 4].x() * c[i].y();
  return std::abs(a) / 2;
}

/// The single-marker candidates of `s`: its own when given, else IPPE on its corners.
std::vector<CamPose> candidate_cameras(const SeenMarker& s, const vision::CameraModel& cam) {
  std::vector<std::pair<cv::Vec3d, cv::Vec3d>> rt;
  for (const auto& [r, t] : s.candidates) rt.push_back({{r.x(), r.y(), r.z()}, {t.x(), t.y(), t.z()}});
  if (rt.empty()) {
    const double h = s.marker->size_m / 2;
    const std::vector<cv::Point3d> obj{{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    std::vector<cv::Point2d> img;
    for (const auto& c : s.corners_px) img.emplace_back(c.x(), c.y());
    std::vector<cv::Mat> rv, tv;
    cv::solvePnPGeneric(obj, img, cv::Mat(cam.camera_matrix()), cam.distortion(), rv, tv, false, cv::SOLVEPNP_IPPE_SQUARE);
    for (size_t i = 0; i < rv.size(); ++i) rt.push_back({cv::Vec3d(rv[i]), cv::Vec3d(tv[i])});
  }
  std::vector<CamPose> out;
  for (const auto& [r, t] : rt) {
    const CamPose in_marker = from_rt(r, t);  // the camera in the marker's frame
    out.push_back({s.marker->rot * in_marker.rot, s.marker->pos_m + s.marker->rot * in_marker.pos});
  }
  return out;
}

}  // namespace

std::optional<Eigen::Matrix<double, 6, 6>> pose_covariance(
    const std::function<Eigen::VectorXd(const Eigen::Vector3d&, const Eigen::Vector3d&)>& pixels_at, double sigma) {
  const Eigen::VectorXd x0 = pixels_at(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  Eigen::MatrixXd J(x0.size(), 6);
  const double eps = 1e-6;
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(k) = eps;
    J.col(k) = (pixels_at(d.head<3>(), d.tail<3>()) - pixels_at(-d.head<3>(), -d.tail<3>())) / (2 * eps);
  }
  const Eigen::Matrix<double, 6, 6> info = J.transpose() * J;
  Eigen::JacobiSVD<Eigen::Matrix<double, 6, 6>> svd(info);
  if (!(svd.singularValues()(5) > 1e-9 * svd.singularValues()(0))) return std::nullopt;
  Eigen::Matrix<double, 6, 6> cov = sigma * sigma * info.inverse();
  return Eigen::Matrix<double, 6, 6>(0.5 * (cov + cov.transpose()));
}

std::array<Eigen::Vector3d, 4> MapMarker::corners_world() const {
  const double h = size_m / 2;
  const std::array<Eigen::Vector3d, 4> local{Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0),
                                             Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
  std::array<Eigen::Vector3d, 4> w;
  for (int i = 0; i < 4; ++i) w[i] = pos_m + rot * local[i];
  return w;
}

MapMarker floor_marker(int id, double size_m, double x_m, double y_m, double heading_rad, double height_m) {
  MapMarker m;
  m.id = id;
  m.size_m = size_m;
  m.pos_m = {x_m, y_m, -height_m};
  const Eigen::Vector3d fwd(std::cos(heading_rad), std::sin(heading_rad), 0);
  const Eigen::Vector3d right(-std::sin(heading_rad), std::cos(heading_rad), 0);
  m.rot.col(0) = right;  // marker x: image right
  m.rot.col(1) = fwd;    // marker y: towards the marker's top edge
  m.rot.col(2) = Eigen::Vector3d(0, 0, -1);  // out of the face: up
  return m;
}

MarkerMapById world_markers(const vision::MarkerMap& map, const Eigen::Matrix3d& rot_world_map,
                            const Eigen::Vector3d& pos_world_map_m) {
  MarkerMapById out;
  for (const auto& [id, m] : map.markers()) {
    cv::Matx33d r;
    cv::Rodrigues(m.rvec, r);
    MapMarker w;
    w.id = id;
    w.size_m = m.size_m > 0 ? m.size_m : map.size_m();
    w.rot = rot_world_map * to_eigen(r);
    w.pos_m = pos_world_map_m + rot_world_map * Eigen::Vector3d(m.tvec[0], m.tvec[1], m.tvec[2]);
    out[id] = w;
  }
  return out;
}

CameraMount camera_mount(const vision::CameraModel& cam, const vision::PtuAngles& ptu) {
  const Eigen::Matrix3d r_bp = to_eigen(vision::ptu_to_body(ptu));
  const auto& m = cam.mounting();
  CameraMount out;
  out.rot_body_cam = r_bp * to_eigen(m.camera_to_ptu);
  out.pos_body_m = Eigen::Vector3d(m.ptu_pivot_body_m[0], m.ptu_pivot_body_m[1], m.ptu_pivot_body_m[2]) +
                   r_bp * Eigen::Vector3d(m.camera_offset_ptu_m[0], m.camera_offset_ptu_m[1], m.camera_offset_ptu_m[2]);
  return out;
}

double reprojection_rms_px(const std::vector<SeenMarker>& seen, const vision::CameraModel& cam,
                           const CameraMount& mount, const Eigen::Vector3d& pos_m, const Eigen::Quaterniond& att) {
  const CamPose c = camera_of_body(mount, pos_m, att.toRotationMatrix());
  double sum = 0;
  int n = 0;
  for (const auto& s : seen) {
    const auto w = s.marker->corners_world();
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector2d px;
      if (!project(cam, c, w[i], px)) return std::numeric_limits<double>::infinity();
      sum += (px - s.corners_px[i]).squaredNorm();
      ++n;
    }
  }
  return n ? std::sqrt(sum / n) : std::numeric_limits<double>::infinity();
}

std::optional<PoseFix> locate_body(const std::vector<SeenMarker>& seen, const vision::CameraModel& cam,
                                   const CameraMount& mount, double t_s, const NavEstimate* predicted,
                                   const LocateParams& p) {
  if (seen.empty()) return std::nullopt;
  // Start from the marker largest in the image (the best conditioned), the candidate nearest the prediction.
  const SeenMarker* start = &seen.front();
  for (const auto& s : seen)
    if (polygon_area(s.corners_px) > polygon_area(start->corners_px)) start = &s;
  const auto cands = candidate_cameras(*start, cam);
  if (cands.empty()) return std::nullopt;
  CamPose c = cands.front();
  if (predicted && cands.size() > 1) {
    const Eigen::Matrix3d r_pred = predicted->att.toRotationMatrix() * mount.rot_body_cam;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& k : cands) {
      const double ang = Eigen::AngleAxisd(r_pred.transpose() * k.rot).angle();
      if (ang < best) best = ang, c = k;
    }
  }
  // Joint refinement over every corner seen.
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const auto& s : seen) {
    const auto w = s.marker->corners_world();
    for (int i = 0; i < 4; ++i) {
      obj.emplace_back(w[i].x(), w[i].y(), w[i].z());
      img.emplace_back(s.corners_px[i].x(), s.corners_px[i].y());
    }
  }
  cv::Vec3d rvec, tvec;
  to_rt(c, rvec, tvec);
  cv::solvePnP(obj, img, cv::Mat(cam.camera_matrix()), cam.distortion(), rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
  c = from_rt(rvec, tvec);

  PoseFix f;
  f.t_s = t_s;
  f.markers = static_cast<int>(seen.size());
  Eigen::Matrix3d r_wb;
  body_of_camera(mount, c, f.pos_m, r_wb);
  f.att = Eigen::Quaterniond(r_wb).normalized();
  if (reprojection_rms_px(seen, cam, mount, f.pos_m, f.att) > p.max_reprojection_px) return std::nullopt;

  // Covariance: every corner's pixel over (dp world, dth body).
  const auto cov = pose_covariance(
      [&](const Eigen::Vector3d& dp, const Eigen::Vector3d& dth) {
        const Eigen::Matrix3d r = r_wb * Eigen::Quaterniond(Eigen::AngleAxisd(dth.norm(), dth.norm() > 0 ? dth.normalized() : Eigen::Vector3d::UnitX())).toRotationMatrix();
        const CamPose cp = camera_of_body(mount, f.pos_m + dp, r);
        Eigen::VectorXd out(2 * obj.size());
        for (size_t i = 0; i < obj.size(); ++i) {
          Eigen::Vector2d px(0, 0);
          project(cam, cp, Eigen::Vector3d(obj[i].x, obj[i].y, obj[i].z), px);
          out.segment<2>(2 * static_cast<Eigen::Index>(i)) = px;
        }
        return out;
      },
      p.pixel_sigma);
  if (!cov) return std::nullopt;
  f.cov = *cov;
  return f;
}

}  // namespace kestrel::kernel
