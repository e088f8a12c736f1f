// PNG and JPEG header parsing without decoding (read_image_header): PNG's IHDR and chunk walk to IEND
// (PNG spec, section 5), JPEG's marker segments up to SOFn and the entropy-coded data up to EOI
// (ITU T.81, annex B). Every length is checked against the bytes present before it is used.
#include <array>
#include <cstring>

#include "kestrel/vision/image_io.hpp"

namespace kestrel::vision {
namespace {

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}
std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

constexpr std::array<std::uint8_t, 8> kPngMagic = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

ImageHeader png_header(std::span<const std::uint8_t> b, const std::string& source) {
  if (b.size() < 8 + 25 || std::memcmp(b.data() + 12, "IHDR", 4) != 0 || be32(b.data() + 8) != 13)
    throw ImageError(source, "a PNG with an IHDR chunk first (the file is too short or damaged)");
  const std::uint8_t* ih = b.data() + 16;
  ImageHeader h;
  h.format = ImageFormat::kPng;
  const std::uint32_t w = be32(ih), hh = be32(ih + 4);
  if (w == 0 || hh == 0 || w > 0x7fffffffu || hh > 0x7fffffffu)
    throw ImageError(source, "a PNG with a width and height between 1 and 2^31-1");
  h.width = static_cast<int>(w);
  h.height = static_cast<int>(hh);
  h.bit_depth = ih[8];
  switch (ih[9]) {
    case 0: h.channels = 1; break;
    case 2: h.channels = 3; break;
    case 3: h.channels = 3; break;
    case 4: h.channels = 2; break;
    case 6: h.channels = 4; break;
    default: throw ImageError(source, "a PNG colour type 0, 2, 3, 4 or 6, got " + std::to_string(ih[9]));
  }
  // Walk the chunks: each is length(4) type(4) data(length) crc(4); the last must be IEND.
  std::size_t pos = 8;
  bool iend = false;
  while (pos + 12 <= b.size()) {
    const std::uint32_t len = be32(b.data() + pos);
    if (len > b.size() - pos - 12) break;
    const bool is_end = std::memcmp(b.data() + pos + 4, "IEND", 4) == 0;
    pos += 12 + std::size_t{len};
    if (is_end) {
      iend = true;
      break;
    }
  }
  if (!iend) throw ImageError(source, "a complete PNG ending in an IEND chunk (the file is truncated)");
  return h;
}

ImageHeader jpeg_header(std::span<const std::uint8_t> b, const std::string& source) {
  std::size_t pos = 2;
  ImageHeader h;
  h.format = ImageFormat::kJpeg;
  bool have_sof = false;
  const std::string truncated = "a complete JPEG ending in an EOI marker (the file is truncated)";
  while (true) {
    if (pos + 4 > b.size()) throw ImageError(source, truncated);
    if (b[pos] != 0xff) throw ImageError(source, "a JPEG marker at byte " + std::to_string(pos));
    const std::uint8_t m = b[pos + 1];
    if (m == 0xff) {  // fill byte
      ++pos;
      continue;
    }
    if (m == 0xd8 || (m >= 0xd0 && m <= 0xd7) || m == 0x01) {  // SOI, RSTn, TEM: no length
      pos += 2;
      continue;
    }
    if (m == 0xd9) throw ImageError(source, "JPEG scan data before the end-of-image marker");
    const std::size_t len = be16(b.data() + pos + 2);
    if (len < 2 || pos + 2 + len > b.size()) throw ImageError(source, truncated);
    const bool sof = (m >= 0xc0 && m <= 0xcf) && m != 0xc4 && m != 0xc8 && m != 0xcc;
    if (sof) {
      if (len < 8) throw ImageError(source, "a JPEG frame header (SOF) of at least 8 bytes");
      const std::uint8_t* s = b.data() + pos + 4;
      h.bit_depth = s[0];
      h.height = be16(s + 1);
      h.width = be16(s + 3);
      h.channels = s[5];
      if (h.width == 0 || h.height == 0)
        throw ImageError(source, "a JPEG frame header with a non-zero width and height");
      have_sof = true;
    }
    pos += 2 + len;
    if (m == 0xda) break;  // SOS: entropy-coded data follows
  }
  if (!have_sof) throw ImageError(source, "a JPEG frame header (SOF) before the scan");
  // Entropy-coded data (and any further scans) up to EOI: FF00 is a stuffed byte, FFD0..D7 restart
  // markers; other markers (DHT, SOS of progressive scans, ...) carry a length.
  while (pos + 1 < b.size()) {
    if (b[pos] != 0xff) {
      ++pos;
      continue;
    }
    const std::uint8_t m = b[pos + 1];
    if (m == 0xd9) return h;
    if (m == 0x00 || m == 0xff || (m >= 0xd0 && m <= 0xd7)) {
      pos += (m == 0xff) ? 1 : 2;
      continue;
    }
    if (pos + 4 > b.size()) break;
    const std::size_t len = be16(b.data() + pos + 2);
    if (len < 2) break;
    pos += 2 + len;
  }
  throw ImageError(source, truncated);
}

}  // namespace

ImageHeader read_image_header(std::span<const std::uint8_t> bytes, const std::string& source) {
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), kPngMagic.data(), 8) == 0) return png_header(bytes, source);
  if (bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff) return jpeg_header(bytes, source);
  throw ImageError(source, "a PNG or JPEG image (the file starts with neither signature)");
}

}  // namespace kestrel::vision
