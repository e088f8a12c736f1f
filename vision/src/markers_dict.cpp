// Marker dictionaries by OpenCV's names, custom ArUco dictionaries from OpenCV's YAML, and marker
// images. AprilTag families keep OpenCV's copy of their codes for drawing (the same codes, drawn
// in the same orientation as libapriltag's tag images) and libapriltag's family for detection.
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

extern "C" {
#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
}

#include "kestrel/core/input_error.hpp"
#include "markers_internal.hpp"
#include "yaml_subset.hpp"

namespace kestrel::vision {

namespace {

struct Named {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const Named kNamed[] = {
    {"DICT_4X4_50", cv::aruco::DICT_4X4_50, nullptr, nullptr},
    {"DICT_4X4_100", cv::aruco::DICT_4X4_100, nullptr, nullptr},
    {"DICT_4X4_250", cv::aruco::DICT_4X4_250, nullptr, nullptr},
    {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, nullptr, nullptr},
    {"DICT_5X5_50", cv::aruco::DICT_5X5_50, nullptr, nullptr},
    {"DICT_5X5_100", cv::aruco::DICT_5X5_100, nullptr, nullptr},
    {"DICT_5X5_250", cv::aruco::DICT_5X5_250, nullptr, nullptr},
    {"DICT_5X5_1000", cv::aruco::DICT_5X5_1000, nullptr, nullptr},
    {"DICT_6X6_50", cv::aruco::DICT_6X6_50, nullptr, nullptr},
    {"DICT_6X6_100", cv::aruco::DICT_6X6_100, nullptr, nullptr},
    {"DICT_6X6_250", cv::aruco::DICT_6X6_250, nullptr, nullptr},
    {"DICT_6X6_1000", cv::aruco::DICT_6X6_1000, nullptr, nullptr},
    {"DICT_7X7_50", cv::aruco::DICT_7X7_50, nullptr, nullptr},
    {"DICT_7X7_100", cv::aruco::DICT_7X7_100, nullptr, nullptr},
    {"DICT_7X7_250", cv::aruco::DICT_7X7_250, nullptr, nullptr},
    {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, nullptr, nullptr},
    {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, nullptr, nullptr},
    {"DICT_APRILTAG_16h5", cv::aruco::DICT_APRILTAG_16h5, tag16h5_create, tag16h5_destroy},
    {"DICT_APRILTAG_25h9", cv::aruco::DICT_APRILTAG_25h9, tag25h9_create, tag25h9_destroy},
    {"DICT_APRILTAG_36h10", cv::aruco::DICT_APRILTAG_36h10, tag36h10_create, tag36h10_destroy},
    {"DICT_APRILTAG_36h11", cv::aruco::DICT_APRILTAG_36h11, tag36h11_create, tag36h11_destroy},
};

}  // namespace

std::vector<std::string> MarkerDictionary::known_names() {
  std::vector<std::string> out;
  for (const auto& n : kNamed) out.emplace_back(n.name);
  return out;
}

MarkerDictionary MarkerDictionary::by_name(std::string_view name) {
  for (const auto& n : kNamed) {
    if (name != n.name) continue;
    auto impl = std::make_shared<detail::DictionaryImpl>();
    impl->aruco = cv::aruco::getPredefinedDictionary(n.id);
    if (n.create) {
      impl->family = n.create();
      impl->destroy = n.destroy;
    }
    MarkerDictionary d;
    d.name = n.name;
    d.marker_bits = impl->aruco->markerSize;
    d.size = impl->aruco->bytesList.rows;
    d.apriltag = n.create != nullptr;
    d.impl = std::move(impl);
    return d;
  }
  std::string known;
  for (const auto& n : kNamed) known += (known.empty() ? "" : ", ") + std::string(n.name);
  throw core::InputError("--dict", "a marker dictionary named as OpenCV's (" + known + "), got '" + std::string(name) + "'");
}

namespace {

// The file OpenCV's aruco module writes (nmarkers, markersize, marker_0 ... as '0'/'1' strings), read
// by yaml_subset: cv::FileStorage's YAML parser can loop for ever on malformed input.
MarkerDictionary read_dictionary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path, "a readable OpenCV YAML dictionary file");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (ss.str().size() > (16u << 20)) throw core::InputError(path, "a dictionary file of at most 16 MiB");
  const detail::YamlNode root = detail::parse_yaml(ss.str(), path);
  if (!root.is_map()) throw core::InputError(path, "an OpenCV YAML dictionary (nmarkers, markersize, marker_0, ...)");
  std::unordered_map<std::string, const detail::YamlNode*> fields;
  for (std::size_t k = 0; k < root.keys.size(); ++k) fields.emplace(root.keys[k], &root.items[k]);
  auto field = [&](const std::string& key) -> const detail::YamlNode* {
    const auto it = fields.find(key);
    return it == fields.end() ? nullptr : it->second;
  };
  const detail::YamlNode *nn = field("nmarkers"), *nb = field("markersize");
  const long long n = nn && nn->is_int() ? nn->as_int() : -1;
  const long long bits = nb && nb->is_int() ? nb->as_int() : -1;
  if (n <= 0 || n > 100000) throw core::InputError(path, "field 'nmarkers': a positive marker count (at most 100000)");
  if (bits < 3 || bits > 12) throw core::InputError(path, "field 'markersize': cells per side, 3 to 12");
  cv::Mat bytes;
  for (long long i = 0; i < n; ++i) {
    const std::string key = "marker_" + std::to_string(i);
    const detail::YamlNode* node = field(key);
    const std::string code = node && node->is_scalar() ? node->text : std::string();
    if (code.size() != static_cast<size_t>(bits * bits) || code.find_first_not_of("01") != std::string::npos)
      throw core::InputError(path, node ? node->line : 0, 0,
                             "field '" + key + "': a string of " + std::to_string(bits * bits) + " '0'/'1' characters");
    cv::Mat m(static_cast<int>(bits), static_cast<int>(bits), CV_8UC1);
    for (long long j = 0; j < bits * bits; ++j) m.data[j] = code[static_cast<size_t>(j)] == '1' ? 1 : 0;
    bytes.push_back(cv::aruco::Dictionary::getByteListFromBits(m));
  }
  auto impl = std::make_shared<detail::DictionaryImpl>();
  impl->aruco = cv::makePtr<cv::aruco::Dictionary>(bytes, bits, 1);
  MarkerDictionary d;
  d.name = path;
  d.marker_bits = static_cast<int>(bits);
  d.size = static_cast<int>(n);
  d.impl = std::move(impl);
  return d;
}

}  // namespace

MarkerDictionary MarkerDictionary::from_file(const std::string& path) {
  try {
    return read_dictionary(path);
  } catch (const core::InputError&) {
    throw;
  } catch (const std::exception&) {  // cv::Exception and the standard exceptions of OpenCV's YAML parser
    throw core::InputError(path, "an OpenCV YAML dictionary (nmarkers, markersize, marker_<i>), not readable as YAML");
  }
}

cv::Mat MarkerDictionary::draw(int id, int side_px, int quiet_cells) const {
  if (!impl || id < 0 || id >= size) throw std::out_of_range("MarkerDictionary::draw: no marker " + std::to_string(id));
  cv::Mat marker;
  impl->aruco->drawMarker(id, side_px, marker, 1);
  if (quiet_cells <= 0) return marker;
  const int q = static_cast<int>(std::lround(static_cast<double>(side_px) * quiet_cells / (marker_bits + 2)));
  cv::Mat out;
  cv::copyMakeBorder(marker, out, q, q, q, q, cv::BORDER_CONSTANT, cv::Scalar(255));
  return out;
}

}  // namespace kestrel::vision
