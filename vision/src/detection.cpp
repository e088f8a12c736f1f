// Detection basics: class names, IoU, and the META.csv reader (image, altitude_m, tilt_deg).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/detection.hpp"

namespace kestrel::vision {

const char* class_name(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPerson: return "person";
    case ObjectClass::kCar: return "car";
    case ObjectClass::kBicycle: return "bicycle";
    case ObjectClass::kVehicle: return "vehicle";
  }
  return "?";
}

double iou(const Box& a, const Box& b) {
  const int ix = std::min(a.xmax, b.xmax) - std::max(a.xmin, b.xmin) + 1;
  const int iy = std::min(a.ymax, b.ymax) - std::max(a.ymin, b.ymin) + 1;
  if (ix <= 0 || iy <= 0) return 0.0;
  const double inter = double(ix) * iy;
  return inter / (double(a.width()) * a.height() + double(b.width()) * b.height() - inter);
}

namespace {

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    cell.erase(0, cell.find_first_not_of(" \t"));
    cell.erase(cell.find_last_not_of(" \t\r") + 1);
    out.push_back(cell);
  }
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

double number(const std::string& text, const std::string& src, int line, int col, const char* what) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    throw core::InputError(src, line, col, std::string("column ") + what + ": a number, got '" + text + "'");
  return v;
}

}  // namespace

std::map<std::string, FrameMeta> read_meta_csv(const std::filesystem::path& path) {
  const std::string src = path.string();
  std::ifstream in(path);
  if (!in) throw core::InputError(src, "a readable META.csv file");
  std::string line;
  if (!std::getline(in, line)) throw core::InputError(src, 1, 0, "a header image,altitude_m,tilt_deg");
  const auto header = split_csv(line);
  auto col_of = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw core::InputError(src, 1, 0, std::string("a header column '") + name + "'");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t ci = col_of("image"), ca = col_of("altitude_m"), ct = col_of("tilt_deg");
  std::map<std::string, FrameMeta> out;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto cells = split_csv(line);
    if (cells.size() < header.size())
      throw core::InputError(src, n, 0, std::to_string(header.size()) + " columns, got " + std::to_string(cells.size()));
    FrameMeta m;
    m.line = n;
    m.altitude_m = number(cells[ca], src, n, int(ca) + 1, "altitude_m");
    m.tilt_deg = number(cells[ct], src, n, int(ct) + 1, "tilt_deg");
    if (!(m.altitude_m > 0)) throw core::InputError(src, n, int(ca) + 1, "column altitude_m: an altitude above 0 m");
    if (!(m.tilt_deg > 0 && m.tilt_deg <= 90))
      throw core::InputError(src, n, int(ct) + 1, "column tilt_deg: a tilt in (0, 90] degrees");
    const std::string name = std::filesystem::path(cells[ci]).filename().string();
    if (name.empty()) throw core::InputError(src, n, int(ci) + 1, "column image: an image file name");
    if (!out.emplace(name, m).second) throw core::InputError(src, n, int(ci) + 1, "one row per image; '" + name + "' repeats");
  }
  return out;
}

}  // namespace kestrel::vision
