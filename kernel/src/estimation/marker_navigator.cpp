// The marker detector feeding marker navigation and the landing pad tracker (see marker_navigator.hpp).
#include "kestrel/kernel/estimation/marker_navigator.hpp"

#include <utility>

namespace kestrel::kernel {

namespace {
Eigen::Vector3d vec(const cv::Vec3d& v) { return {v[0], v[1], v[2]}; }
}  // namespace

MarkerNavigator::MarkerNavigator(MarkerMapById map, vision::CameraModel cam, CameraMount mount,
                                 const std::string& dictionary, const LocateParams& locate)
    : map_(std::move(map)), cam_(std::move(cam)), mount_(mount), locate_(locate),
      detector_(vision::MarkerDictionary::by_name(dictionary), map_.empty() ? 0.2 : map_.begin()->second.size_m) {}

std::vector<SeenMarker> MarkerNavigator::mapped(const std::vector<vision::MarkerObservation>& obs) const {
  std::vector<SeenMarker> out;
  for (const auto& o : obs) {
    auto it = map_.find(o.id);
    if (it == map_.end()) continue;
    SeenMarker s;
    s.marker = &it->second;
    for (int i = 0; i < 4; ++i) s.corners_px[i] = {o.corners[i].x, o.corners[i].y};
    const double scale = it->second.size_m / detector_.size_m();  // poses scale with the marker's size
    s.candidates.push_back({vec(o.best.rvec), vec(o.best.tvec) * scale});
    s.candidates.push_back({vec(o.alternative.rvec), vec(o.alternative.tvec) * scale});
    out.push_back(s);
  }
  return out;
}

std::optional<PoseFix> MarkerNavigator::process(const cv::Mat& frame, double t_s, const NavEstimate* predicted) {
  last_ = detector_.detect(frame, cam_);
  return locate_body(mapped(last_), cam_, mount_, t_s, predicted, locate_);
}

PadTracker::PadTracker(int pad_id, double size_m, vision::CameraModel cam, CameraMount mount,
                       const std::string& dictionary)
    : pad_id_(pad_id), cam_(std::move(cam)), mount_(mount),
      detector_(vision::MarkerDictionary::by_name(dictionary), size_m) {}

bool PadTracker::process(const cv::Mat& frame, double t_s, const NavEstimate& x) {
  ++frames_;
  for (const auto& o : detector_.detect(frame, cam_)) {
    if (o.id != pad_id_) continue;
    observe(o, t_s, x);
    return true;
  }
  return false;
}

void PadTracker::observe(const vision::MarkerObservation& obs, double t_s, const NavEstimate& x) {
  const Eigen::Matrix3d r = x.att.toRotationMatrix();
  pad_ = x.pos_ned_m + r * (mount_.pos_body_m + mount_.rot_body_cam * vec(obs.best.tvec));
  seen_at_s_ = t_s;
  ++seen_;
}

std::optional<Eigen::Vector3d> PadTracker::pad_ned_m(double& seen_at_s) const {
  seen_at_s = seen_at_s_;
  return pad_;
}

}  // namespace kestrel::kernel
