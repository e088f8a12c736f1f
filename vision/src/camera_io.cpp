// OpenCV FileStorage YAML for cameras: the fields OpenCV's calibration tools write
// (camera_matrix, distortion_coefficients, image_width, image_height) plus Kestrel's mounting and
// time offset. Every malformed field is a core::InputError naming the file, the line and the field.
// Read by yaml_subset (cv::FileStorage's YAML parser can loop for ever on malformed input); written by
// cv::FileStorage, so the files stay what OpenCV's own tools read.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include <opencv2/core.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/camera.hpp"
#include "yaml_subset.hpp"

namespace kestrel::vision {

namespace {

using core::InputError;
using detail::YamlNode;

// "field 'x'" with the line it is on, so a user finds it.
[[noreturn]] void bad(const std::string& source, const YamlNode* node, const std::string& what) {
  throw InputError(source, node ? node->line : 0, 0, what);
}

// An !!opencv-matrix (rows, cols, dt, data) or a ROS camera_info matrix (rows, cols, data), as doubles.
// Only single-channel element types; at most 16 values (no camera field needs more: 3x3, distortion
// at most 14), so a few bytes cannot ask for gigabytes.
cv::Mat read_matrix(const YamlNode* node, const std::string& source, const std::string& field) {
  if (!node || node->kind == YamlNode::Kind::Null)
    bad(source, node, "missing field '" + field + "' (an !!opencv-matrix)");
  const YamlNode *rows = node->find("rows"), *cols = node->find("cols"), *data = node->find("data"), *dt = node->find("dt");
  if (!node->is_map() || !rows || !rows->is_int() || !cols || !cols->is_int() || !data || !data->is_seq())
    bad(source, node, "field '" + field + "' is not an !!opencv-matrix (rows, cols, dt, data)");
  if (dt && !(dt->is_scalar() && (dt->text.size() == 1 || (dt->text.size() == 2 && dt->text[0] == '1')) &&
              std::string_view("ucwsifdh").find(dt->text.back()) != std::string_view::npos))
    bad(source, dt, "field '" + field + "': 'dt' must be one single-channel element type (u c w s i f d h), got '" + dt->text + "'");
  const long long r = rows->as_int(), c = cols->as_int();
  const std::size_t n = data->items.size();
  if (r < 1 || c < 1 || r > 16 || c > 16 || r * c > 16 || static_cast<long long>(n) != r * c)
    bad(source, node, "field '" + field + "': expected an !!opencv-matrix of at most 16 values whose data holds rows x cols of them, got " +
                          std::to_string(r) + "x" + std::to_string(c) + " with " + std::to_string(n) + " values");
  cv::Mat m(static_cast<int>(r), static_cast<int>(c), CV_64F);
  for (std::size_t k = 0; k < n; ++k) {
    const YamlNode& v = data->items[k];
    if (!v.is_number()) bad(source, &v, "field '" + field + "': data holds numbers, got '" + v.text + "'");
    const double x = v.as_number();
    if (!std::isfinite(x)) bad(source, &v, "field '" + field + "' holds a non-finite number");
    m.at<double>(static_cast<int>(k)) = x;
  }
  return m;
}

cv::Matx33d matrix3(const YamlNode* node, const std::string& source, const std::string& field) {
  cv::Mat m = read_matrix(node, source, field);
  if (m.rows != 3 || m.cols != 3)
    bad(source, node, "field '" + field + "' must be a 3x3 matrix, got " + std::to_string(m.rows) + "x" + std::to_string(m.cols));
  return cv::Matx33d(m);
}

cv::Vec3d vector3(const YamlNode* node, const std::string& source, const std::string& field) {
  cv::Mat m = read_matrix(node, source, field);
  if (m.total() != 3)
    bad(source, node, "field '" + field + "' must have 3 values (3x1 or 1x3), got " + std::to_string(m.rows) + "x" +
                          std::to_string(m.cols));
  return {m.at<double>(0), m.at<double>(1), m.at<double>(2)};
}

int positive_int(const YamlNode* node, const std::string& source, const std::string& field) {
  if (!node || !node->is_int()) bad(source, node, "field '" + field + "' must be a positive integer");
  const long long v = node->as_int();
  if (v <= 0 || v > 100000) bad(source, node, "field '" + field + "' must be in 1..100000, got " + std::to_string(v));
  return static_cast<int>(v);
}

bool present(const YamlNode* n) { return n && n->kind != YamlNode::Kind::Null; }

CameraModel from_yaml(const YamlNode& root, const std::string& source) {
  if (!root.is_map()) bad(source, &root, "a camera file: a mapping of fields (camera_matrix, distortion_coefficients, ...)");
  const YamlNode* km = root.find("camera_matrix");
  const cv::Matx33d k = matrix3(km, source, "camera_matrix");
  if (!(k(0, 0) > 0) || !(k(1, 1) > 0) || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1)
    bad(source, km, "field 'camera_matrix' must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  std::vector<double> dist;
  if (const YamlNode* dn = root.find("distortion_coefficients"); present(dn)) {
    cv::Mat d = read_matrix(dn, source, "distortion_coefficients");
    if (d.rows != 1 && d.cols != 1)
      bad(source, dn, "field 'distortion_coefficients' must be one row or one column, got " + std::to_string(d.rows) + "x" +
                          std::to_string(d.cols));
    const auto n = d.total();
    if (n != 4 && n != 5 && n != 8)
      bad(source, dn, "field 'distortion_coefficients' must have 4, 5 or 8 values (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                          std::to_string(n));
    dist.assign(d.begin<double>(), d.end<double>());
  }
  cv::Size size;
  const YamlNode *w = root.find("image_width"), *h = root.find("image_height"), *is = root.find("image_size");
  if (present(w) || present(h)) {
    size = {positive_int(w, source, "image_width"), positive_int(h, source, "image_height")};
  } else if (present(is)) {
    if (!is->is_seq() || is->items.size() != 2) bad(source, is, "field 'image_size' must be [width, height]");
    size = {positive_int(&is->items[0], source, "image_size[0]"), positive_int(&is->items[1], source, "image_size[1]")};
  } else {
    // Files written by older tools (e.g. OpenCV's aruco tutorial) carry no size: the principal
    // point is then taken as the image centre.
    size = {static_cast<int>(std::lround(2 * k(0, 2) + 1)), static_cast<int>(std::lround(2 * k(1, 2) + 1))};
    if (size.width <= 0 || size.height <= 0)
      bad(source, km, "no image_width/image_height and the principal point gives no positive size");
  }
  std::string name = "camera";
  if (const YamlNode* nn = root.find("name"); present(nn)) {
    if (!nn->is_scalar()) bad(source, nn, "field 'name': a text");
    name = nn->text;
  }
  // OpenCV's writer takes a value starting with a bracket for the start or end of a structure, so
  // such a name could not be written back (found by vision_camera_fuzzer: an OpenCV assertion).
  if (!name.empty() && std::string_view("{}[]").find(name.front()) != std::string_view::npos)
    bad(source, root.find("name"), "field 'name': a name that does not start with {, }, [ or ]");
  CameraModel cam(name, size, k, dist);
  if (const YamlNode* t = root.find("time_offset_s"); present(t)) {
    if (!t->is_number() || !std::isfinite(t->as_number())) bad(source, t, "field 'time_offset_s' must be a number of seconds");
    cam.set_time_offset_s(t->as_number());
  }
  Mounting m;
  if (const YamlNode* p = root.find("ptu_pivot_body_m"); present(p)) m.ptu_pivot_body_m = vector3(p, source, "ptu_pivot_body_m");
  if (const YamlNode* o = root.find("camera_offset_ptu_m"); present(o))
    m.camera_offset_ptu_m = vector3(o, source, "camera_offset_ptu_m");
  if (const YamlNode* r = root.find("camera_to_ptu"); present(r)) {
    m.camera_to_ptu = matrix3(r, source, "camera_to_ptu");
    const cv::Matx33d e = m.camera_to_ptu.t() * m.camera_to_ptu - cv::Matx33d::eye();
    if (cv::norm(e) > 1e-6 || cv::determinant(m.camera_to_ptu) < 0)
      bad(source, r, "field 'camera_to_ptu' must be a rotation matrix (orthonormal, determinant +1)");
  }
  cam.set_mounting(m);
  return cam;
}

}  // namespace

CameraModel parse_camera_yaml(const std::string& text, const std::string& source) {
  const YamlNode root = detail::parse_yaml(text, source);
  try {
    return from_yaml(root, source);
  } catch (const InputError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw InputError(source, "malformed camera file (" + e.msg + ")");
  }
}

CameraModel read_camera_yaml(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the camera file");
  std::ostringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  if (text.size() > (16u << 20)) throw InputError(path, "a camera file of at most 16 MiB");
  if (text.rfind("%YAML", 0) != 0) text = "%YAML:1.0\n" + text;
  return parse_camera_yaml(text, path);
}

std::string camera_yaml(const CameraModel& cam) {
  cv::FileStorage fs(".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  // A name starting with a bracket would open or close a structure (see from_storage): written quoted.
  const std::string& n = cam.name();
  fs << "name" << (!n.empty() && std::string_view("{}[]").find(n.front()) != std::string_view::npos ? "'" + n + "'" : n);
  fs << "image_width" << cam.image_size().width << "image_height" << cam.image_size().height;
  fs << "camera_matrix" << cv::Mat(cam.camera_matrix());
  if (!cam.distortion().empty()) fs << "distortion_coefficients" << cv::Mat(cam.distortion(), true);
  fs << "time_offset_s" << cam.time_offset_s();
  fs << "ptu_pivot_body_m" << cv::Mat(cam.mounting().ptu_pivot_body_m);
  fs << "camera_offset_ptu_m" << cv::Mat(cam.mounting().camera_offset_ptu_m);
  fs << "camera_to_ptu" << cv::Mat(cam.mounting().camera_to_ptu);
  return fs.releaseAndGetString();
}

void write_camera_yaml(const std::string& path, const CameraModel& cam) { core::write_file_atomic(path, camera_yaml(cam)); }

}  // namespace kestrel::vision
