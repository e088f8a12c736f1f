// Bounded image readers for the vision module. Every image a user hands Kestrel goes through these:
// the PNG or JPEG header is parsed first (dimensions, bit depth, channels) and checked against
// limits BEFORE anything is decoded, so a header claiming 100,000 x 100,000 pixels costs nothing;
// a JPEG must reach its end-of-image marker and a PNG its IEND chunk (a truncated file is refused,
// not decoded to grey); then OpenCV decodes it. Every refusal is an `ImageError` (a core::InputError:
// exit status 2) naming the file and what was expected.
#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

#include <opencv2/core/mat.hpp>

#include "kestrel/core/input_error.hpp"

namespace kestrel::vision {

struct ImageError : core::InputError {
  using core::InputError::InputError;
};

enum class ImageFormat { kPng, kJpeg };

/// What a PNG IHDR or a JPEG SOFn segment says, without decoding the pixels.
struct ImageHeader {
  ImageFormat format = ImageFormat::kPng;
  int width = 0, height = 0;
  int channels = 0;   // 1 grey, 2 grey+alpha, 3 colour, 4 colour+alpha (PNG palette: 3)
  int bit_depth = 0;  // bits per sample: PNG 1..16, JPEG 8 (12 for extended JPEG)
};

struct ImageLimits {
  int max_width = 8192, max_height = 8192;
  std::int64_t max_pixels = 40'000'000;
  std::uintmax_t max_file_bytes = 256u << 20;
};

/// Parses the header of a PNG or JPEG held in `bytes` and checks the file is complete (JPEG: an EOI
/// marker after the scan data; PNG: chunk lengths in bounds and an IEND chunk). `source` names the
/// file in errors. Throws ImageError for anything else.
ImageHeader read_image_header(std::span<const std::uint8_t> bytes, const std::string& source);

/// The whole file, refused (ImageError) if missing, unreadable or over `limits.max_file_bytes`.
std::string read_file_bytes(const std::filesystem::path& path, const ImageLimits& limits = {});

/// An 8-bit image from a PNG/JPEG in memory: header checked against `limits` and against "8 bits
/// per sample" (a 16-bit PNG is refused), then decoded. `grey` true: CV_8UC1 (colour converted);
/// false: CV_8UC3 BGR. The decoded size must equal the header's.
cv::Mat decode_image8(std::span<const std::uint8_t> bytes, const std::string& source, bool grey,
                      const ImageLimits& limits = {});

/// read_file_bytes + decode_image8.
cv::Mat read_image8(const std::filesystem::path& path, bool grey, const ImageLimits& limits = {});

/// A 16-bit single-channel PNG (raw sensor counts), header-checked like decode_image8 -> CV_16UC1.
cv::Mat read_png16(const std::filesystem::path& path, const ImageLimits& limits = {});

}  // namespace kestrel::vision
