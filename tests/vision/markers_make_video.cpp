// Writes the files the `kestrel vision markers` CLI tests read: DIR/camera.yml (a camera YAML) and
// DIR/markers.avi (MJPG, 10 frames of two DICT_6X6_250 markers of 0.1 m rendered while the camera
// moves), and DIR/frame.png (the first frame as an image).
#include <cstdio>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/markers_render.hpp"

int main(int argc, char** argv) {
  using namespace kestrel::vision;
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const CameraModel cam("cli", {640, 480}, cv::Matx33d(600, 0, 319.5, 0, 600, 239.5, 0, 0, 1), {-0.05, 0.01, 0, 0, 0});
  write_camera_yaml(dir + "/camera.yml", cam);
  const auto dict = MarkerDictionary::by_name("DICT_6X6_250");
  const cv::Matx33d flip(1, 0, 0, 0, -1, 0, 0, 0, -1);
  cv::Vec3d rv;
  cv::Rodrigues(flip, rv);
  const std::vector<MapMarker> markers{{17, 0.1, rv, {-0.12, 0.0, 0.0}}, {42, 0.1, rv, {0.12, 0.02, 0.0}}};
  cv::VideoWriter w(dir + "/markers.avi", cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, cam.image_size(), false);
  if (!w.isOpened()) {
    std::fprintf(stderr, "cannot write %s/markers.avi\n", dir.c_str());
    return 1;
  }
  for (int i = 0; i < 10; ++i) {
    MarkerRenderOptions opt;
    opt.seed = static_cast<std::uint64_t>(i + 1);
    const cv::Mat img = render_markers(cam, {0.1 * std::sin(i * 0.3), 0.05 * i - 0.2, 0}, {0.01 * i - 0.05, 0, 0.8 + 0.02 * i},
                                       dict, markers, opt);
    w.write(img);
    if (i == 0) cv::imwrite(dir + "/frame.png", img);
  }
  return 0;
}
