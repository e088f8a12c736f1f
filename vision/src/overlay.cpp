// Detection overlays (overlay.hpp).
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/vision/overlay.hpp"

namespace kestrel::vision {

cv::Mat draw_detections(const cv::Mat& grey8, const std::vector<Detection>& detections) {
  cv::Mat out;
  cv::cvtColor(grey8, out, cv::COLOR_GRAY2BGR);
  static const cv::Scalar kColour[] = {{0, 0, 255}, {255, 96, 0}, {0, 200, 0}, {255, 255, 0}};
  for (const Detection& d : detections) {
    const cv::Scalar col = kColour[static_cast<int>(d.cls)];
    cv::rectangle(out, cv::Point(d.box.xmin, d.box.ymin), cv::Point(d.box.xmax, d.box.ymax), col, 1);
    char label[32];
    std::snprintf(label, sizeof label, "%s %.2f", class_name(d.cls), d.score);
    cv::putText(out, label, cv::Point(d.box.xmin, std::max(8, d.box.ymin - 2)), cv::FONT_HERSHEY_PLAIN, 0.7, col, 1);
  }
  return out;
}

void write_png_atomic(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", image, png)) throw std::runtime_error(path.string() + ": cannot encode PNG");
  core::AtomicFile f(path);
  f.write({reinterpret_cast<const char*>(png.data()), png.size()});
  f.commit();
}

}  // namespace kestrel::vision
