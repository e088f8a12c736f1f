// Bounded image reading: headers parsed and checked before any decoding; every refusal names the
// file and what was expected. Fixtures: tests/vision/data (a text file named .jpg, a 69-byte PNG
// whose header claims 100,000 x 100,000 pixels) and real frames cut or read from shared data.
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "kestrel/vision/image_io.hpp"

namespace kv = kestrel::vision;

namespace {

const std::string kData = std::string(KESTREL_SOURCE_DIR) + "/tests/vision/data/";
const std::string kFrame = std::string(KESTREL_SHARED_DATA) + "/thermal/hit-uav/JPEGImages/0_60_70_0_06614.jpg";

std::string refusal(const std::string& path, bool grey = true) {
  try {
    kv::read_image8(path, grey);
  } catch (const kv::ImageError& e) {
    EXPECT_EQ(e.source, path);
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return {};
}

std::span<const std::uint8_t> as_bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

}  // namespace

TEST(ImageIo, ReadsARealThermalFrameAndItsHeader) {
  const std::string bytes = kv::read_file_bytes(kFrame);
  const kv::ImageHeader h = kv::read_image_header(as_bytes(bytes), kFrame);
  EXPECT_EQ(h.format, kv::ImageFormat::kJpeg);
  EXPECT_EQ(h.width, 640);
  EXPECT_EQ(h.height, 512);
  EXPECT_EQ(h.bit_depth, 8);
  const cv::Mat img = kv::read_image8(kFrame, true);
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.size(), cv::Size(640, 512));
}

TEST(ImageIo, RefusesANonImage) {
  EXPECT_NE(refusal(kData + "not_an_image.jpg").find("a PNG or JPEG image"), std::string::npos);
}

TEST(ImageIo, RefusesAHugeHeaderBeforeDecoding) {
  const std::string what = refusal(kData + "huge_header.png");
  EXPECT_NE(what.find("the header says 100000 x 100000"), std::string::npos) << what;
}

TEST(ImageIo, RefusesA16BitPngWhere8BitIsExpected) {
  const std::string p = std::string(KESTREL_SHARED_DATA) + "/thermal/flir-radiometric/raw16/IR_moving_car.raw16.png";
  const std::string what = refusal(p);
  EXPECT_NE(what.find("an 8-bit image, got 16 bits per sample"), std::string::npos) << what;
  EXPECT_EQ(kv::read_png16(p).type(), CV_16UC1);  // where 16 bits are expected it is read
}

TEST(ImageIo, RefusesATruncatedJpegAtEveryCut) {
  const std::string bytes = kv::read_file_bytes(kFrame);
  for (std::size_t cut : {std::size_t{1}, std::size_t{3}, std::size_t{100}, std::size_t{700}, bytes.size() / 2,
                          bytes.size() - 2}) {
    const std::string part = bytes.substr(0, cut);
    try {
      kv::decode_image8(as_bytes(part), "cut.jpg", true);
      ADD_FAILURE() << "accepted a JPEG cut at " << cut << " of " << bytes.size() << " bytes";
    } catch (const kv::ImageError& e) {
      EXPECT_EQ(e.source, "cut.jpg");
    }
  }
  const std::string what = [&] {
    try {
      kv::decode_image8(as_bytes(bytes.substr(0, bytes.size() / 2)), "cut.jpg", true);
    } catch (const kv::ImageError& e) {
      return std::string(e.what());
    }
    return std::string();
  }();
  EXPECT_NE(what.find("truncated"), std::string::npos) << what;
}

TEST(ImageIo, RefusesATruncatedPng) {
  const std::string bytes =
      kv::read_file_bytes(std::string(KESTREL_SHARED_DATA) + "/thermal/flir-radiometric/raw16/IR_moving_car.preview8.png");
  EXPECT_NO_THROW(kv::decode_image8(as_bytes(bytes), "whole.png", true));
  EXPECT_THROW(kv::decode_image8(as_bytes(bytes.substr(0, bytes.size() - 20)), "cut.png", true), kv::ImageError);
}

TEST(ImageIo, RefusesAMissingFileAndLimitsFileSize) {
  EXPECT_NE(refusal(kData + "no_such.jpg").find("an existing, readable image file"), std::string::npos);
  kv::ImageLimits small;
  small.max_file_bytes = 1000;
  EXPECT_THROW(kv::read_image8(kFrame, true, small), kv::ImageError);
}
