// Frames from images and videos, the JSON lines and the overlays of `kestrel vision markers`.
#include "kestrel/vision/markers_io.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/image_io.hpp"

namespace kestrel::vision {

namespace fs = std::filesystem;

namespace {

bool looks_like_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") return true;
  std::ifstream in(p, std::ios::binary);
  unsigned char b[4] = {0, 0, 0, 0};
  in.read(reinterpret_cast<char*>(b), 4);
  return (b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') || (b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF);
}

// Rounded to `digits` decimals (a division, so the result is the double nearest the decimal).
double round_to(double v, int digits) {
  const double s = std::pow(10.0, digits);
  return std::round(v * s) / s;
}

}  // namespace

struct MarkerFrames::Impl {
  std::vector<fs::path> inputs;
  size_t next_input = 0;
  fs::path current;
  cv::VideoCapture video;
  long long announced = 0, read = 0;
  cv::Size size;
};

MarkerFrames::MarkerFrames(std::vector<fs::path> inputs) : impl_(std::make_unique<Impl>()) {
  impl_->inputs = std::move(inputs);
}
MarkerFrames::~MarkerFrames() = default;
const fs::path& MarkerFrames::current_file() const { return impl_->current; }

bool MarkerFrames::next(cv::Mat& grey, std::string& name) {
  auto& s = *impl_;
  for (;;) {
    if (s.video.isOpened()) {
      cv::Mat frame;
      if (s.video.read(frame) && !frame.empty()) {
        if (frame.size() != s.size)
          throw core::InputError(s.current.string(), "frames of one size; frame " + std::to_string(s.read) + " is " +
                                                         std::to_string(frame.cols) + "x" + std::to_string(frame.rows));
        if (frame.channels() == 1) grey = frame;
        else cv::cvtColor(frame, grey, frame.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
        name = s.current.filename().string() + "#" + std::to_string(s.read++);
        return true;
      }
      s.video.release();
      if (s.announced > 0 && s.read < s.announced)
        throw core::InputError(s.current.string(), "a complete video of the " + std::to_string(s.announced) +
                                                       " frames its header announces; the data ends after frame " +
                                                       std::to_string(s.read) + " (a truncated file?)");
      if (s.read == 0) throw core::InputError(s.current.string(), "a video with at least one decodable frame");
    }
    if (s.next_input >= s.inputs.size()) return false;
    s.current = s.inputs[s.next_input++];
    std::error_code ec;
    if (!fs::is_regular_file(s.current, ec)) throw core::InputError(s.current.string(), "an existing image or video file");
    if (looks_like_image(s.current)) {
      grey = read_image8(s.current, true);
      name = s.current.filename().string();
      return true;
    }
    s.video.open(s.current.string(), cv::CAP_FFMPEG);
    if (!s.video.isOpened())
      throw core::InputError(s.current.string(), "a PNG or JPEG image, or a video OpenCV's FFmpeg backend can open (AVI, MP4, MKV, ...)");
    s.announced = static_cast<long long>(s.video.get(cv::CAP_PROP_FRAME_COUNT));
    s.size = cv::Size(static_cast<int>(s.video.get(cv::CAP_PROP_FRAME_WIDTH)), static_cast<int>(s.video.get(cv::CAP_PROP_FRAME_HEIGHT)));
    if (s.size.width <= 0 || s.size.height <= 0 || s.size.width > 8192 || s.size.height > 8192)
      throw core::InputError(s.current.string(), "a video of at most 8192 x 8192 pixels");
    s.read = 0;
  }
}

std::string markers_json_line(const std::string& name, const std::vector<MarkerObservation>& obs) {
  nlohmann::json line = {{"image", name}, {"markers", nlohmann::json::array()}};
  for (const auto& o : obs) {
    nlohmann::json c = nlohmann::json::array();
    for (const auto& p : o.corners) c.push_back({round_to(p.x, 3), round_to(p.y, 3)});
    nlohmann::json r = nlohmann::json::array(), t = nlohmann::json::array();
    for (int i = 0; i < 3; ++i) {
      r.push_back(round_to(o.best.rvec[i], 6));
      t.push_back(round_to(o.best.tvec[i], 6));
    }
    line["markers"].push_back({{"id", o.id}, {"corners", c}, {"rvec", r}, {"tvec", t},
                               {"reprojection_px", round_to(o.best.reprojection_px, 4)}, {"ambiguous", o.ambiguous}});
  }
  return line.dump();
}

cv::Mat draw_markers(const cv::Mat& grey, const std::vector<MarkerObservation>& obs, const CameraModel& camera,
                     double size_m) {
  cv::Mat out;
  if (grey.channels() == 1) cv::cvtColor(grey, out, cv::COLOR_GRAY2BGR);
  else out = grey.clone();
  const cv::Mat dist = camera.distortion().empty() ? cv::Mat() : cv::Mat(camera.distortion(), true);
  for (const auto& o : obs) {
    std::vector<cv::Point> poly;
    for (const auto& p : o.corners) poly.emplace_back(cvRound(p.x * 16), cvRound(p.y * 16));
    cv::polylines(out, std::vector<std::vector<cv::Point>>{poly}, true, cv::Scalar(0, 255, 255), 1, cv::LINE_AA, 4);
    cv::rectangle(out, cv::Rect(cvRound(o.corners[0].x) - 2, cvRound(o.corners[0].y) - 2, 5, 5), cv::Scalar(0, 0, 255), 1);
    const cv::Point2f c = (o.corners[0] + o.corners[1] + o.corners[2] + o.corners[3]) * 0.25f;
    cv::putText(out, std::to_string(o.id), cv::Point(cvRound(c.x) + 4, cvRound(c.y) - 4), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(255, 0, 255), 1, cv::LINE_AA);
    if (!std::isfinite(o.best.reprojection_px)) continue;
    const float l = static_cast<float>(size_m / 2);
    const std::vector<cv::Point3f> axes{{0, 0, 0}, {l, 0, 0}, {0, l, 0}, {0, 0, l}};
    std::vector<cv::Point2f> px;
    cv::projectPoints(axes, o.best.rvec, o.best.tvec, camera.camera_matrix(), dist, px);
    const cv::Scalar grey_c(160, 160, 160);
    const cv::Scalar colours[3] = {o.ambiguous ? grey_c : cv::Scalar(0, 0, 255), o.ambiguous ? grey_c : cv::Scalar(0, 255, 0),
                                   o.ambiguous ? grey_c : cv::Scalar(255, 0, 0)};
    for (int i = 0; i < 3; ++i) cv::line(out, px[0], px[static_cast<size_t>(i + 1)], colours[i], 2, cv::LINE_AA);
  }
  return out;
}

}  // namespace kestrel::vision
