// The thesis pipeline (detect_thesis.hpp): body-temperature or local-contrast threshold, moment
// ellipses filtered by eq. 2.1-2.2, Haar confirmation on the colour frame when there is one.
#include <algorithm>
#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detect_thesis.hpp"

#ifndef KESTREL_HAAR_DIR
#define KESTREL_HAAR_DIR "/usr/share/opencv4/haarcascades"
#endif

namespace kestrel::vision {

double projected_size_px(double size_m, double range_m, double hfov_deg, int width_px) {
  const double fov_m = 2.0 * range_m * std::tan(hfov_deg * std::numbers::pi / 360.0);  // eq. 2.1
  return size_m * width_px / fov_m;                                                   // eq. 2.2
}

namespace {

struct Blob {
  cv::Rect rect;
  double major_px, minor_px, contrast;
};

// Connected regions of `mask` with their moment ellipse (axes = 4 sqrt(eigenvalues of the second
// central moments): exact for a filled ellipse) and mean contrast.
std::vector<Blob> blobs(const cv::Mat& mask, const cv::Mat& contrast) {
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  std::vector<double> sx(n), sy(n), sxx(n), syy(n), sxy(n), sc(n);
  std::vector<int> cnt(n);
  for (int y = 0; y < labels.rows; ++y) {
    const int* l = labels.ptr<int>(y);
    const float* c = contrast.ptr<float>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const int k = l[x];
      if (k == 0) continue;
      ++cnt[k];
      sx[k] += x; sy[k] += y; sxx[k] += double(x) * x; syy[k] += double(y) * y; sxy[k] += double(x) * y;
      sc[k] += c[x];
    }
  }
  std::vector<Blob> out;
  for (int k = 1; k < n; ++k) {
    const double m = cnt[k];
    const double mx = sx[k] / m, my = sy[k] / m;
    const double cxx = sxx[k] / m - mx * mx + 1.0 / 12, cyy = syy[k] / m - my * my + 1.0 / 12;
    const double cxy = sxy[k] / m - mx * my;
    const double tr = cxx + cyy, det = cxx * cyy - cxy * cxy;
    const double disc = std::sqrt(std::max(0.0, tr * tr / 4 - det));
    Blob b;
    b.rect = cv::Rect(stats.at<int>(k, cv::CC_STAT_LEFT), stats.at<int>(k, cv::CC_STAT_TOP),
                      stats.at<int>(k, cv::CC_STAT_WIDTH), stats.at<int>(k, cv::CC_STAT_HEIGHT));
    b.major_px = 4 * std::sqrt(tr / 2 + disc);
    b.minor_px = 4 * std::sqrt(std::max(1e-9, tr / 2 - disc));
    b.contrast = sc[k] / m;
    out.push_back(b);
  }
  return out;
}

class ThesisDetector final : public Detector {
 public:
  explicit ThesisDetector(ThesisConfig c) : c_(std::move(c)) {
    const std::string dir = c_.haar_dir.empty() ? KESTREL_HAAR_DIR : c_.haar_dir;
    for (const char* f : {"haarcascade_fullbody.xml", "haarcascade_upperbody.xml"}) {
      cv::CascadeClassifier cc;
      if (!cc.load(dir + "/" + f))
        throw core::InputError(dir + "/" + f, "a Haar cascade (Debian package opencv-data)");
      cascades_.push_back(std::move(cc));
    }
  }
  std::string name() const override { return "thesis"; }

  std::vector<Detection> detect(const ThermalFrame& frame, const std::optional<FrameMeta>& meta,
                                const cv::Mat& colour) override {
    // Threshold: body temperature in C, or local contrast in grey levels.
    cv::Mat contrast, person_mask, car_mask;
    if (frame.radiometric()) {
      cv::Mat t = frame.celsius.clone();
      cv::patchNaNs(t, -273.0);
      cv::Mat bg;
      cv::blur(t, bg, cv::Size(c_.contrast_window_px, c_.contrast_window_px));
      contrast = t - bg;
      person_mask = (t >= c_.body_min_c) & (t <= c_.body_max_c);
      car_mask = cv::Mat::zeros(t.size(), CV_8U);  // vehicles: not a body-temperature question
    } else {
      cv::Mat g, bg;
      frame.grey8.convertTo(g, CV_32F);
      cv::blur(g, bg, cv::Size(c_.contrast_window_px, c_.contrast_window_px));
      contrast = g - bg;
      person_mask = contrast > c_.person_contrast;
      car_mask = contrast > c_.car_contrast;
    }
    const int w = frame.grey8.cols;
    // Sizes from eq. 2.1-2.2 at the slant range to the frame centre (altitude / sin(tilt)).
    double range_lo, range_hi;
    if (meta) {
      const double r = meta->altitude_m / std::sin(meta->tilt_deg * std::numbers::pi / 180);
      range_lo = r * 0.8;
      range_hi = r * 1.25;
    } else {
      range_lo = c_.default_altitude_m / c_.default_range_factor;
      range_hi = c_.default_altitude_m * c_.default_range_factor;
    }
    std::vector<Detection> out;
    auto keep = [&](const std::vector<Blob>& bs, ObjectClass cls, double min_m, double max_m, double max_ratio,
                    double contrast_scale) {
      const double lo = std::max(2.0, projected_size_px(min_m, range_hi, c_.hfov_deg, w));
      const double hi = projected_size_px(max_m, range_lo, c_.hfov_deg, w);
      for (const Blob& b : bs) {
        if (b.major_px < lo || b.major_px > hi || b.major_px / b.minor_px > max_ratio) continue;
        Detection d;
        d.cls = cls;
        d.box = {b.rect.x, b.rect.y, b.rect.x + b.rect.width - 1, b.rect.y + b.rect.height - 1};
        d.score = std::clamp(b.contrast / contrast_scale, 0.0, 1.0);
        out.push_back(d);
      }
    };
    keep(blobs(person_mask, contrast), ObjectClass::kPerson, c_.person_min_m, c_.person_max_m, c_.person_max_ratio,
         frame.radiometric() ? 10.0 : 4 * c_.person_contrast);
    if (!frame.radiometric())
      keep(blobs(car_mask, contrast), ObjectClass::kCar, c_.car_min_m, c_.car_max_m, c_.car_max_ratio,
           4 * c_.car_contrast);
    if (!colour.empty()) confirm(out, colour, frame.grey8.size());
    return out;
  }

 private:
  // Haar confirmation: a person candidate stays if a cascade fires in the colour frame's region
  // around it (the thermal box scaled to the colour frame, grown 2x, upscaled so the cascade's window
  // fits). Assumes aligned cameras (same optical axis); geolocate-then-project is the general case.
  void confirm(std::vector<Detection>& dets, const cv::Mat& colour, cv::Size thermal) {
    cv::Mat grey;
    cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
    const double sx = double(colour.cols) / thermal.width, sy = double(colour.rows) / thermal.height;
    std::erase_if(dets, [&](const Detection& d) {
      if (d.cls != ObjectClass::kPerson) return false;
      const double cx = (d.box.xmin + d.box.xmax) / 2.0 * sx, cy = (d.box.ymin + d.box.ymax) / 2.0 * sy;
      const double hw = d.box.width() * sx, hh = d.box.height() * sy;
      cv::Rect roi(int(cx - hw), int(cy - hh), int(2 * hw) + 1, int(2 * hh) + 1);
      roi &= cv::Rect(0, 0, grey.cols, grey.rows);
      if (roi.area() == 0) return true;
      cv::Mat patch;
      const double up = std::max(1.0, 64.0 / std::min(roi.width, roi.height));
      cv::resize(grey(roi), patch, cv::Size(), up, up, cv::INTER_LINEAR);
      for (auto& cc : cascades_) {
        std::vector<cv::Rect> hits;
        cc.detectMultiScale(patch, hits, 1.1, 2);
        if (!hits.empty()) return false;
      }
      return true;
    });
  }

  ThesisConfig c_;
  std::vector<cv::CascadeClassifier> cascades_;
};

}  // namespace

std::unique_ptr<Detector> make_thesis_detector(const ThesisConfig& config) {
  return std::make_unique<ThesisDetector>(config);
}

}  // namespace kestrel::vision
