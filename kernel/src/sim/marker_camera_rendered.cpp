// The rendered-image source of pose fixes: renderer, detector, navigator (see marker_camera.hpp).
#include <opencv2/imgproc.hpp>

#include "kestrel/kernel/estimation/marker_navigator.hpp"
#include "kestrel/kernel/sim/marker_camera.hpp"

namespace kestrel::kernel::sim {

struct RenderedMarkerPoses::Detector {
  MarkerNavigator nav;
};

RenderedMarkerPoses::RenderedMarkerPoses(const RigidBody& body, const MarkerMapById& map, const gis::LatLonAlt& home,
                                         vision::CameraModel cam, const vision::PtuAngles& ptu, double rate_hz,
                                         std::uint64_t seed, const LocateParams& locate)
    : body_(body), map_(map), home_(home), renderer_(marker_scene(map, home, seed)), ptu_(ptu),
      mount_(camera_mount(cam, ptu)), rate_{rate_hz, 0}, locate_(locate) {
  camera_ = renderer_.add_camera(cam, vision::Band::Colour);
  detector_ = std::make_unique<Detector>(Detector{MarkerNavigator(map_, cam, mount_, "DICT_4X4_50", locate_)});
}

RenderedMarkerPoses::~RenderedMarkerPoses() = default;

void RenderedMarkerPoses::poll(double t_s, const NavEstimate* predicted, std::vector<PoseFix>& out) {
  if (!rate_.due(t_s)) return;
  ++frames_;
  renderer_.render(camera_, vehicle_pose(body_.state(), home_), ptu_, t_s, frame_);
  cv::cvtColor(frame_, grey_, cv::COLOR_BGR2GRAY);
  if (auto f = detector_->nav.process(grey_, t_s, predicted)) {
    out.push_back(*f);
    ++fixes_;
  }
}

}  // namespace kestrel::kernel::sim
