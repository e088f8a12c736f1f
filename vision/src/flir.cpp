// FLIR radiometric JPEG parsing (the layout documented by ExifTool's FLIR.pm): APP1 segments that
// start "FLIR\0" 0x01 <index> <last index> are concatenated into an FFF container: "FFF\0", creator,
// a big-endian version (100) and record directory offset/count at 0x14/0x18/0x1c; 32-byte directory
// entries (type u16, subtype u16, version u32, id u32, offset u32, length u32, ...). Record type 1
// (RawData): byte-order word (2), width and height (u16 at 2, 4), pixels from byte 32; type 0x20
// (CameraInfo): emissivity, object distance, reflected and atmospheric temperature (kelvin) as
// floats at 0x20..0x2c, Planck R1, B, F at 0x58, 0x5c, 0x60, O (int32) and R2 at 0x308, 0x30c.
#include <bit>
#include <cstring>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "kestrel/vision/image_io.hpp"
#include "kestrel/vision/thermal.hpp"

namespace kestrel::vision {
namespace {

struct Reader {
  const std::vector<std::uint8_t>& d;
  std::size_t base, size;
  bool little;
  const std::string& source;
  void need(std::size_t off, std::size_t n) const {
    if (off + n > size) throw ImageError(source, "a FLIR record long enough for byte " + std::to_string(off + n));
  }
  std::uint32_t u32(std::size_t off) const {
    need(off, 4);
    const std::uint8_t* p = d.data() + base + off;
    return little ? (std::uint32_t{p[3]} << 24 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[1]} << 8 | p[0])
                  : (std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3]);
  }
  std::uint16_t u16(std::size_t off) const {
    need(off, 2);
    const std::uint8_t* p = d.data() + base + off;
    return static_cast<std::uint16_t>(little ? (p[1] << 8 | p[0]) : (p[0] << 8 | p[1]));
  }
  double f32(std::size_t off) const { return std::bit_cast<float>(u32(off)); }
};

std::vector<std::uint8_t> fff_container(const std::string& bytes, const std::string& source) {
  const auto* b = reinterpret_cast<const std::uint8_t*>(bytes.data());
  std::vector<std::uint8_t> fff;
  std::size_t pos = 2;
  if (bytes.size() < 4 || b[0] != 0xff || b[1] != 0xd8) throw ImageError(source, "a FLIR radiometric JPEG");
  while (pos + 4 <= bytes.size() && b[pos] == 0xff) {
    const std::uint8_t m = b[pos + 1];
    const std::size_t len = (std::size_t{b[pos + 2]} << 8) | b[pos + 3];
    if (len < 2 || pos + 2 + len > bytes.size()) break;
    if (m == 0xe1 && len >= 10 && std::memcmp(b + pos + 4, "FLIR\0", 5) == 0)
      fff.insert(fff.end(), b + pos + 12, b + pos + 2 + len);
    if (m == 0xda) break;
    pos += 2 + len;
  }
  if (fff.size() < 0x20 || std::memcmp(fff.data(), "FFF\0", 4) != 0)
    throw ImageError(source, "a FLIR radiometric JPEG (APP1 \"FLIR\" segments holding an FFF container)");
  return fff;
}

}  // namespace

RadiometricFrame read_flir_radiometric(const std::filesystem::path& path) {
  return parse_flir_radiometric(read_file_bytes(path), path.string());
}

RadiometricFrame parse_flir_radiometric(const std::string& bytes, const std::string& src) {
  const std::vector<std::uint8_t> fff = fff_container(bytes, src);
  const Reader head{fff, 0, fff.size(), false, src};
  const std::uint32_t version = head.u32(0x14);
  const bool little = !(version >= 100 && version < 200);
  const Reader top{fff, 0, fff.size(), little, src};
  const std::uint32_t dir = top.u32(0x18), count = top.u32(0x1c);
  if (count > 1024) throw ImageError(src, "a FLIR record directory of at most 1024 entries");
  RadiometricFrame out;
  bool have_raw = false, have_cam = false;
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::size_t e = std::size_t{dir} + 32u * i;
    const std::uint16_t type = top.u16(e);
    const std::uint32_t off = top.u32(e + 12), len = top.u32(e + 16);
    if (type == 0) continue;
    if (std::size_t{off} + len > fff.size()) throw ImageError(src, "FLIR record " + std::to_string(i) + " inside the container");
    if (type != 1 && type != 0x20) continue;
    const Reader probe{fff, off, len, true, src};
    const Reader rec{fff, off, len, probe.u16(0) == 2, src};
    if (type == 1) {
      const int w = rec.u16(2), h = rec.u16(4);
      if (w == 0 || h == 0 || w > 4096 || h > 4096) throw ImageError(src, "a FLIR raw image of 1..4096 pixels a side");
      rec.need(32, 8);
      const std::uint8_t* px = fff.data() + off + 32;
      if (std::memcmp(px, "\x89PNG", 4) == 0) {  // a 16-bit PNG whose samples are little-endian
        const std::span<const std::uint8_t> png(px, len - 32);
        const ImageHeader ph = read_image_header(png, src + " (RawThermalImage)");
        if (ph.width != w || ph.height != h || ph.bit_depth != 16 || ph.channels != 1)
          throw ImageError(src, "a 16-bit grey RawThermalImage PNG of the record's size");
        const cv::Mat buf(1, static_cast<int>(png.size()), CV_8UC1, const_cast<std::uint8_t*>(png.data()));
        cv::Mat raw = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
        if (raw.type() != CV_16UC1 || raw.cols != w || raw.rows != h)
          throw ImageError(src, "a decodable 16-bit RawThermalImage PNG");
        raw.forEach<std::uint16_t>([](std::uint16_t& v, const int*) { v = static_cast<std::uint16_t>(v << 8 | v >> 8); });
        out.raw16 = raw;
      } else {
        rec.need(32, std::size_t{2} * w * h);
        out.raw16.create(h, w, CV_16UC1);
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) out.raw16.at<std::uint16_t>(y, x) = rec.u16(32 + 2 * (static_cast<std::size_t>(y) * w + x));
      }
      have_raw = true;
    } else {
      PlanckConstants& k = out.constants;
      k.emissivity = rec.f32(0x20);
      k.object_distance_m = rec.f32(0x24);
      k.reflected_c = rec.f32(0x28) - 273.15;
      k.atmospheric_c = rec.f32(0x2c) - 273.15;
      k.r1 = rec.f32(0x58);
      k.b = rec.f32(0x5c);
      k.f = rec.f32(0x60);
      k.o = static_cast<std::int32_t>(rec.u32(0x308));
      k.r2 = rec.f32(0x30c);
      rec.need(0xd4, 32);
      const char* model = reinterpret_cast<const char*>(fff.data() + off + 0xd4);
      out.camera.assign(model, strnlen(model, 32));
      if (!(k.r1 > 0 && k.r2 > 0 && k.b > 0 && k.emissivity > 0 && k.emissivity <= 1))
        throw ImageError(src, "FLIR Planck constants R1, R2, B > 0 and an emissivity in (0, 1]");
      have_cam = true;
    }
  }
  if (!have_raw) throw ImageError(src, "a FLIR RawData record (raw 16-bit sensor counts)");
  if (!have_cam) throw ImageError(src, "a FLIR CameraInfo record (the Planck constants)");
  return out;
}

}  // namespace kestrel::vision
