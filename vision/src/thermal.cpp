// Planck conversion of raw counts to temperatures and the thermal-frame reader that picks
// radiometric (FLIR) or relative 8-bit reading by what the file holds.
#include <cmath>
#include <limits>

#include <opencv2/core.hpp>

#include "kestrel/vision/image_io.hpp"
#include "kestrel/vision/thermal.hpp"

namespace kestrel::vision {

double planck_celsius(double raw, const PlanckConstants& k) {
  const double s = raw + k.o;
  if (s <= 0) return std::numeric_limits<double>::quiet_NaN();
  const double arg = k.r1 / (k.r2 * s) + k.f;
  if (arg <= 1) return std::numeric_limits<double>::quiet_NaN();
  return k.b / std::log(arg) - 273.15;
}

double planck_raw(double celsius, const PlanckConstants& k) {
  return k.r1 / (k.r2 * (std::exp(k.b / (celsius + 273.15)) - k.f)) - k.o;
}

cv::Mat raw_to_celsius(const cv::Mat& raw16, const PlanckConstants& k, bool emissivity_corrected) {
  CV_Assert(raw16.type() == CV_16UC1);
  // A look-up table over the 65,536 possible counts: exact, and cheap for any frame size.
  std::vector<float> lut(65536);
  const double refl = emissivity_corrected ? planck_raw(k.reflected_c, k) : 0.0;
  for (int v = 0; v < 65536; ++v) {
    const double s = emissivity_corrected ? (v - (1 - k.emissivity) * refl) / k.emissivity : v;
    lut[v] = static_cast<float>(planck_celsius(s, k));
  }
  cv::Mat out(raw16.size(), CV_32FC1);
  for (int y = 0; y < raw16.rows; ++y) {
    const auto* in = raw16.ptr<std::uint16_t>(y);
    auto* o = out.ptr<float>(y);
    for (int x = 0; x < raw16.cols; ++x) o[x] = lut[in[x]];
  }
  return out;
}

ThermalFrame read_thermal(const std::filesystem::path& path) {
  ThermalFrame f;
  const std::string bytes = read_file_bytes(path);
  const std::span<const std::uint8_t> b(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  const bool flir = bytes.find(std::string("FLIR\0\1", 6)) != std::string::npos &&
                    read_image_header(b, path.string()).format == ImageFormat::kJpeg;
  if (flir) {
    const RadiometricFrame r = parse_flir_radiometric(bytes, path.string());
    f.celsius = raw_to_celsius(r.raw16, r.constants);
    cv::Mat finite = f.celsius.clone();
    cv::patchNaNs(finite, 0.0);
    cv::normalize(finite, f.grey8, 0, 255, cv::NORM_MINMAX, CV_8U);
    return f;
  }
  f.grey8 = decode_image8(b, path.string(), true);
  return f;
}

}  // namespace kestrel::vision
