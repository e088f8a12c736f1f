// Bounded decoding: the header (image_header.cpp) is checked against the limits and the expected bit
// depth before OpenCV allocates anything; the decoded size is checked against the header.
#include <fstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "kestrel/vision/image_io.hpp"

namespace kestrel::vision {
namespace {

void check_limits(const ImageHeader& h, const std::string& source, const ImageLimits& limits) {
  if (h.width > limits.max_width || h.height > limits.max_height ||
      std::int64_t{h.width} * h.height > limits.max_pixels)
    throw ImageError(source, "an image of at most " + std::to_string(limits.max_width) + " x " +
                                 std::to_string(limits.max_height) + " pixels (" +
                                 std::to_string(limits.max_pixels) + " in all); the header says " +
                                 std::to_string(h.width) + " x " + std::to_string(h.height));
}

cv::Mat decode_checked(std::span<const std::uint8_t> bytes, const std::string& source, int flags,
                       const ImageHeader& h) {
  const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data()));
  cv::Mat img;
  try {
    img = cv::imdecode(buf, flags);
  } catch (const cv::Exception& e) {
    throw ImageError(source, std::string("a decodable image (the decoder said: ") + e.what() + ")");
  }
  if (img.empty()) throw ImageError(source, "a decodable PNG or JPEG (the decoder refused the data)");
  if (img.cols != h.width || img.rows != h.height)
    throw ImageError(source, "decoded pixels matching the header's " + std::to_string(h.width) + " x " +
                                 std::to_string(h.height));
  return img;
}

}  // namespace

std::string read_file_bytes(const std::filesystem::path& path, const ImageLimits& limits) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw ImageError(path.string(), "an existing, readable image file (" + ec.message() + ")");
  if (size > limits.max_file_bytes)
    throw ImageError(path.string(), "an image file of at most " + std::to_string(limits.max_file_bytes) + " bytes");
  std::ifstream in(path, std::ios::binary);
  std::string bytes(size, '\0');
  if (!in || !in.read(bytes.data(), static_cast<std::streamsize>(size)))
    throw ImageError(path.string(), "a readable image file");
  return bytes;
}

cv::Mat decode_image8(std::span<const std::uint8_t> bytes, const std::string& source, bool grey,
                      const ImageLimits& limits) {
  const ImageHeader h = read_image_header(bytes, source);
  check_limits(h, source, limits);
  if (h.bit_depth != 8 && !(h.format == ImageFormat::kPng && h.bit_depth < 8))
    throw ImageError(source, "an 8-bit image, got " + std::to_string(h.bit_depth) + " bits per sample");
  return decode_checked(bytes, source, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR, h);
}

cv::Mat read_image8(const std::filesystem::path& path, bool grey, const ImageLimits& limits) {
  const std::string bytes = read_file_bytes(path, limits);
  return decode_image8({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, path.string(), grey,
                       limits);
}

cv::Mat read_png16(const std::filesystem::path& path, const ImageLimits& limits) {
  const std::string bytes = read_file_bytes(path, limits);
  const std::span<const std::uint8_t> b(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  const ImageHeader h = read_image_header(b, path.string());
  check_limits(h, path.string(), limits);
  if (h.format != ImageFormat::kPng || h.bit_depth != 16 || h.channels != 1)
    throw ImageError(path.string(), "a 16-bit single-channel PNG of raw sensor counts");
  cv::Mat img = decode_checked(b, path.string(), cv::IMREAD_UNCHANGED, h);
  if (img.type() != CV_16UC1) throw ImageError(path.string(), "a 16-bit single-channel PNG of raw sensor counts");
  return img;
}

}  // namespace kestrel::vision
