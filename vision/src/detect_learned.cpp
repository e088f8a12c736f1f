// The learned detector (detect_learned.hpp): OpenCV dnn forward pass, peak decoding, Platt scaling.
// The net's input is fixed at the training frame size (640x512): a smaller frame is padded with
// zeros at the right and bottom, a larger one scaled down to fit first, and boxes mapped back.
#include <algorithm>
#include <cmath>
#include <fstream>

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

#include <nlohmann/json.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detect_learned.hpp"

namespace kestrel::vision {

namespace {

// Flush-to-zero and denormals-are-zero for the forward pass only (restored after): activations that
// decay towards zero in the net's deep layers otherwise fall into the slow subnormal path of the x86
// FPU. Only values below 1.2e-38 change (to zero). Its gain alone was not measured: the VM's
// run-to-run noise (up to 1.6x) is larger.
class DenormalsAreZero {
 public:
#if defined(__SSE__)
  DenormalsAreZero() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040u); }
  ~DenormalsAreZero() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#endif
};

struct ClassCalibration {
  double a = 1, b = 0, threshold = 0.5;
};

class LearnedDetector final : public Detector {
 public:
  LearnedDetector(const std::filesystem::path& stem, double threshold_scale) {
    const std::string json_path = stem.string() + ".json", onnx_path = stem.string() + ".onnx";
    std::ifstream in(json_path);
    if (!in) throw core::InputError(json_path, "the detector's calibration file (STEM.json beside STEM.onnx)");
    try {
      const nlohmann::json j = nlohmann::json::parse(in);
      width_ = j.at("input").at("width").get<int>();
      height_ = j.at("input").at("height").get<int>();
      scale_ = j.at("input").at("scale").get<double>();
      stride_ = j.at("stride").get<int>();
      const auto& classes = j.at("classes");
      static const char* kNames[] = {"person", "car", "bicycle", "vehicle"};
      if (classes.size() != 4) throw core::InputError(json_path, "classes person, car, bicycle, vehicle");
      for (int c = 0; c < 4; ++c) {
        if (classes[c].get<std::string>() != kNames[c])
          throw core::InputError(json_path, "classes person, car, bicycle, vehicle in that order");
        const auto& k = j.at("calibration").at(kNames[c]);
        calib_[c] = {k.at("a").get<double>(), k.at("b").get<double>(),
                     std::min(1.0, k.at("threshold").get<double>() * threshold_scale)};
      }
    } catch (const nlohmann::json::exception& e) {
      throw core::InputError(json_path, std::string("a detector calibration JSON: ") + e.what());
    }
    if (width_ <= 0 || height_ <= 0 || width_ % 32 || height_ % 32 || stride_ <= 0)
      throw core::InputError(json_path, "an input size that is a multiple of 32 and a positive stride");
    if (!std::filesystem::exists(onnx_path)) throw core::InputError(onnx_path, "the detector's ONNX model");
    try {
      net_ = cv::dnn::readNetFromONNX(onnx_path);
    } catch (const cv::Exception& e) {
      throw core::InputError(onnx_path, std::string("an ONNX model OpenCV's dnn can load: ") + e.what());
    }
    net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }
  std::string name() const override { return "learned"; }

  std::vector<Detection> detect(const ThermalFrame& frame, const std::optional<FrameMeta>&, const cv::Mat&) override {
    const cv::Mat& g = frame.grey8;
    const double fit = std::min({1.0, double(width_) / g.cols, double(height_) / g.rows});
    cv::Mat scaled = g;
    if (fit < 1.0) cv::resize(g, scaled, cv::Size(), fit, fit, cv::INTER_AREA);
    cv::Mat input = cv::Mat::zeros(height_, width_, CV_8UC1);
    scaled.copyTo(input(cv::Rect(0, 0, std::min(scaled.cols, width_), std::min(scaled.rows, height_))));
    const cv::Mat blob = cv::dnn::blobFromImage(input, scale_);
    net_.setInput(blob);
    std::vector<cv::Mat> outs;
    {
      const DenormalsAreZero daz;
      net_.forward(outs, std::vector<cv::String>{"heat", "reg"});
    }
    return decode(outs[0], outs[1], fit, g.size());
  }

 private:
  std::vector<Detection> decode(const cv::Mat& heat, const cv::Mat& reg, double fit, cv::Size frame) const {
    const int hs = heat.size[2], ws = heat.size[3];
    const auto plane = [&](const cv::Mat& m, int c) { return m.ptr<float>(0, c); };
    std::vector<Detection> out;
    const int valid_w = std::min(ws, int(std::ceil(frame.width * fit / stride_)));
    const int valid_h = std::min(hs, int(std::ceil(frame.height * fit / stride_)));
    for (int c = 0; c < 4; ++c) {
      const float* h = plane(heat, c);
      const ClassCalibration& k = calib_[c];
      // p >= threshold  <=>  logit >= (logit(threshold) - b) / a   (a > 0)
      const double t = std::clamp(k.threshold, 1e-6, 1 - 1e-6);
      const float min_logit = k.a > 0 ? float((std::log(t / (1 - t)) - k.b) / k.a) : -1e9f;
      for (int y = 0; y < valid_h; ++y)
        for (int x = 0; x < valid_w; ++x) {
          const float v = h[y * ws + x];
          if (v < min_logit) continue;
          bool peak = true;
          for (int dy = -1; dy <= 1 && peak; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const int yy = y + dy, xx = x + dx;
              if ((dy || dx) && yy >= 0 && yy < hs && xx >= 0 && xx < ws && h[yy * ws + xx] > v) {
                peak = false;
                break;
              }
            }
          if (!peak) continue;
          const double p = 1.0 / (1.0 + std::exp(-(k.a * v + k.b)));
          if (p < k.threshold) continue;
          const int i = y * ws + x;
          const double bw = std::exp(plane(reg, 0)[i]) * stride_, bh = std::exp(plane(reg, 1)[i]) * stride_;
          const double cx = (x + plane(reg, 2)[i]) * stride_, cy = (y + plane(reg, 3)[i]) * stride_;
          Detection d;
          d.cls = static_cast<ObjectClass>(c);
          d.score = p;
          const auto px = [&](double v, int limit) { return std::clamp(int(std::lround(v / fit)), 0, limit - 1); };
          d.box = {px(cx - bw / 2, frame.width), px(cy - bh / 2, frame.height), px(cx + bw / 2 - 1, frame.width),
                   px(cy + bh / 2 - 1, frame.height)};
          out.push_back(d);
        }
    }
    std::sort(out.begin(), out.end(), [](const Detection& a, const Detection& b) { return a.score > b.score; });
    return out;
  }

  cv::dnn::Net net_;
  int width_ = 0, height_ = 0, stride_ = 4;
  double scale_ = 1.0 / 255;
  ClassCalibration calib_[4];
};

}  // namespace

std::unique_ptr<Detector> make_learned_detector(const LearnedDetectorConfig& config) {
  return std::make_unique<LearnedDetector>(config.stem(), config.threshold_scale);
}

std::unique_ptr<Detector> make_learned_detector(const std::filesystem::path& stem, double threshold_scale) {
  return std::make_unique<LearnedDetector>(stem, threshold_scale);
}

}  // namespace kestrel::vision
