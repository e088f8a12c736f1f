// The downward camera over a landing pad (see pad_camera.hpp).
#include "kestrel/kernel/sim/pad_camera.hpp"

#include <opencv2/imgproc.hpp>

#include "kestrel/kernel/sim/marker_camera.hpp"

namespace kestrel::kernel::sim {

namespace {
double marker_side(double pad_m) { return pad_m * 120.0 / 159.0; }  // pad_size_for_marker's inverse

MarkerMapById pad_map(const PadCameraParams& p) {
  MarkerMapById m;
  m[p.marker_id] = floor_marker(p.marker_id, marker_side(p.pad_size_m), p.pad_ne_m.x(), p.pad_ne_m.y(), 0, 0.02);
  return m;
}
}  // namespace

PadCamera::PadCamera(const RigidBody& body, const gis::LatLonAlt& home, const PadCameraParams& p)
    : PadCamera(body, home, p, vision::CameraModel::from_fov("down", {640, 480}, 90), vision::PtuAngles{0, 90}) {}

PadCamera::PadCamera(const RigidBody& body, const gis::LatLonAlt& home, const PadCameraParams& p, vision::CameraModel cam,
                     const vision::PtuAngles& ptu)
    : body_(body), p_(p), home_(home),
      renderer_(marker_scene(pad_map(p), home, p.seed, std::max(10.0, p.pad_ne_m.norm() + 10), 0.01)), ptu_(ptu),
      tracker_(p.marker_id, marker_side(p.pad_size_m), cam, camera_mount(cam, ptu)) {
  camera_ = renderer_.add_camera(cam, vision::Band::Colour);
}

bool PadCamera::step(double t_s, const NavEstimate& nav) {
  if (t_s + 1e-9 < next_s_) return false;
  while (next_s_ <= t_s + 1e-9) next_s_ += 1.0 / p_.rate_hz;
  const vision::VehiclePose pose = vehicle_pose(body_.state(), home_);
  renderer_.render(camera_, pose, ptu_, t_s, frame_);
  if (occluded_) {
    for (const auto& v : renderer_.visible(camera_, pose, ptu_)) {
      const cv::Rect box = v.box + cv::Size(1, 1);
      cv::rectangle(frame_, box, cv::Scalar(90, 100, 95), cv::FILLED);  // a tarpaulin over the pad
    }
  }
  cv::cvtColor(frame_, grey_, cv::COLOR_BGR2GRAY);
  tracker_.process(grey_, t_s, nav);
  return true;
}

}  // namespace kestrel::kernel::sim
