// The marker scene, the true camera pose and the projected-corners source (see marker_camera.hpp).
#include "kestrel/kernel/sim/marker_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace kestrel::kernel::sim {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
}

double pad_size_for_marker(double marker_m) { return marker_m * 159.0 / 120.0; }

vision::Scene marker_scene(const MarkerMapById& map, const gis::LatLonAlt& home, std::uint64_t seed,
                           double half_extent_m, double ground_res_m) {
  vision::Scene scene;
  scene.origin = home;
  scene.seed = seed;
  scene.half_extent_m = half_extent_m;
  scene.ground_res_m = ground_res_m;
  for (const auto& [id, m] : map) {
    if (id < 0 || id >= 50) throw std::invalid_argument("marker_scene: marker ids must be 0..49 (DICT_4X4_50)");
    if ((m.rot.col(2) - Eigen::Vector3d(0, 0, -1)).norm() > 1e-6)
      throw std::invalid_argument("marker_scene: marker " + std::to_string(id) + " does not lie face up");
    vision::SceneObject o;
    o.kind = vision::ObjectKind::LandingPad;
    o.n_m = m.pos_m.x();
    o.e_m = m.pos_m.y();
    o.heading_deg = std::atan2(m.rot(1, 1), m.rot(0, 1)) * kDeg;  // the marker's top edge
    o.size_m = pad_size_for_marker(m.size_m);
    o.marker_id = id;
    scene.objects.push_back(o);
  }
  return scene;
}

vision::VehiclePose vehicle_pose(const RigidBodyState& s, const gis::LocalFrame& home) {
  vision::VehiclePose v;
  v.position = home.to_geodetic(gis::Ned{s.pos_ned_m.x(), s.pos_ned_m.y(), s.pos_ned_m.z()});
  const Eigen::Vector3d rpy = euler_rpy(s.att);
  v.roll_deg = rpy.x() * kDeg, v.pitch_deg = rpy.y() * kDeg, v.yaw_deg = rpy.z() * kDeg;
  return v;
}

std::vector<SeenMarker> projected_markers(const MarkerMapById& map, const vision::CameraModel& cam,
                                          const CameraMount& mount, const RigidBodyState& s) {
  const Eigen::Matrix3d r_wc = s.att.toRotationMatrix() * mount.rot_body_cam;
  const Eigen::Vector3d p_wc = s.pos_ned_m + s.att.toRotationMatrix() * mount.pos_body_m;
  std::vector<SeenMarker> out;
  for (const auto& [id, m] : map) {
    SeenMarker seen;
    seen.marker = &m;
    const auto w = m.corners_world();
    bool ok = true;
    for (int i = 0; i < 4 && ok; ++i) {
      const Eigen::Vector3d pc = r_wc.transpose() * (w[i] - p_wc);
      cv::Point2d px;
      ok = pc.z() > 0.05 && cam.project(cv::Vec3d(pc.x(), pc.y(), pc.z()), px) && cam.inside(px);
      seen.corners_px[i] = {px.x, px.y};
    }
    if (ok) out.push_back(seen);
  }
  return out;
}

EskfParams eskf_params_for(const SensorParams& s) {
  EskfParams p;
  p.accel_noise_density = s.accel_noise_mps2 / std::sqrt(s.imu_rate_hz);
  p.gyro_noise_density = s.gyro_noise_radps / std::sqrt(s.imu_rate_hz);
  p.accel_bias_walk = std::max(s.accel_bias_walk, 1e-5);
  p.gyro_bias_walk = std::max(s.gyro_bias_walk, 1e-6);
  p.init_accel_bias_sigma = std::max(2 * s.accel_bias_mps2, 1e-3);
  p.init_gyro_bias_sigma = std::max(2 * s.gyro_bias_radps, 1e-4);
  return p;
}

bool CameraRate::due(double t_s) {
  if (t_s + 1e-9 < next_s) return false;
  while (next_s <= t_s + 1e-9) next_s += 1.0 / rate_hz;
  return true;
}

ProjectedMarkerPoses::ProjectedMarkerPoses(const RigidBody& body, const MarkerMapById& map, vision::CameraModel cam,
                                           const vision::PtuAngles& ptu, double rate_hz, double pixel_noise_px,
                                           std::uint64_t seed, const LocateParams& locate)
    : body_(body), map_(map), cam_(std::move(cam)), mount_(camera_mount(cam_, ptu)), rate_{rate_hz, 0},
      noise_px_(pixel_noise_px), rng_(seed ^ 0x50524f4aULL), locate_(locate) {}

void ProjectedMarkerPoses::poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) {
  if (!rate_.due(t_s)) return;
  ++frames_;
  auto seen = projected_markers(map_, cam_, mount_, body_.state());
  for (auto& s : seen)
    for (auto& c : s.corners_px) c += Eigen::Vector2d(rng_.normal(noise_px_), rng_.normal(noise_px_));
  if (auto f = locate_body(seen, cam_, mount_, t_s, predicted, locate_)) {
    out.push_back(*f);
    ++fixes_;
  }
}

}  // namespace kestrel::kernel::sim
