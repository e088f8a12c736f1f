// OpenCV FileStorage YAML for cameras: the fields OpenCV's calibration tools write
// (camera_matrix, distortion_coefficients, image_width, image_height) plus Kestrel's mounting and
// time offset. Every malformed field is a core::InputError naming the file and the field.
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>

#include <opencv2/core.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

namespace {

using core::InputError;

cv::Mat read_matrix(const cv::FileNode& node, const std::string& source, const std::string& field) {
  if (node.empty()) throw InputError(source, "missing field '" + field + "' (an !!opencv-matrix)");
  // OpenCV allocates rows x cols before it reads the data: a matrix claiming more elements than its
  // data holds (or than any camera field needs: at most 3x3, distortion at most 14 values) is refused
  // first, so a few bytes cannot ask for gigabytes.
  const cv::FileNode rows = node["rows"], cols = node["cols"], data = node["data"];
  if (!node.isMap() || !rows.isInt() || !cols.isInt() || !data.isSeq())
    throw InputError(source, "field '" + field + "' is not an !!opencv-matrix (rows, cols, dt, data)");
  const long long r = static_cast<int>(rows), c = static_cast<int>(cols);
  if (r < 1 || c < 1 || r * c > 16 || static_cast<long long>(data.size()) != r * c)
    throw InputError(source, "field '" + field + "': expected an !!opencv-matrix of at most 16 values whose data holds rows x cols of them, got " +
                                 std::to_string(r) + "x" + std::to_string(c) + " with " + std::to_string(data.size()) + " values");
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    throw InputError(source, "field '" + field + "' is not an !!opencv-matrix (rows, cols, dt, data)");
  }
  if (m.empty()) throw InputError(source, "field '" + field + "' is not an !!opencv-matrix (rows, cols, dt, data)");
  m.convertTo(m, CV_64F);
  for (auto it = m.begin<double>(); it != m.end<double>(); ++it)
    if (!std::isfinite(*it)) throw InputError(source, "field '" + field + "' holds a non-finite number");
  return m;
}

cv::Matx33d matrix3(const cv::FileNode& node, const std::string& source, const std::string& field) {
  cv::Mat m = read_matrix(node, source, field);
  if (m.rows != 3 || m.cols != 3)
    throw InputError(source, "field '" + field + "' must be a 3x3 matrix, got " + std::to_string(m.rows) + "x" +
                                 std::to_string(m.cols));
  return cv::Matx33d(m);
}

cv::Vec3d vector3(const cv::FileNode& node, const std::string& source, const std::string& field) {
  cv::Mat m = read_matrix(node, source, field);
  if (m.total() != 3)
    throw InputError(source, "field '" + field + "' must have 3 values (3x1 or 1x3), got " + std::to_string(m.rows) +
                                 "x" + std::to_string(m.cols));
  return {m.at<double>(0), m.at<double>(1), m.at<double>(2)};
}

int positive_int(const cv::FileNode& node, const std::string& source, const std::string& field) {
  if (!node.isInt()) throw InputError(source, "field '" + field + "' must be a positive integer");
  const int v = static_cast<int>(node);
  if (v <= 0 || v > 100000) throw InputError(source, "field '" + field + "' must be in 1..100000, got " + std::to_string(v));
  return v;
}

CameraModel from_storage(cv::FileStorage& fs, const std::string& source) {
  const cv::Matx33d k = matrix3(fs["camera_matrix"], source, "camera_matrix");
  if (!(k(0, 0) > 0) || !(k(1, 1) > 0) || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1)
    throw InputError(source, "field 'camera_matrix' must be [fx s cx; 0 fy cy; 0 0 1] with fx, fy > 0");
  std::vector<double> dist;
  if (!fs["distortion_coefficients"].empty()) {
    cv::Mat d = read_matrix(fs["distortion_coefficients"], source, "distortion_coefficients");
    if (d.rows != 1 && d.cols != 1)
      throw InputError(source, "field 'distortion_coefficients' must be one row or one column, got " +
                                   std::to_string(d.rows) + "x" + std::to_string(d.cols));
    const auto n = d.total();
    if (n != 4 && n != 5 && n != 8)
      throw InputError(source, "field 'distortion_coefficients' must have 4, 5 or 8 values (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                                   std::to_string(n));
    dist.assign(d.begin<double>(), d.end<double>());
  }
  cv::Size size;
  if (!fs["image_width"].empty() || !fs["image_height"].empty()) {
    size = {positive_int(fs["image_width"], source, "image_width"), positive_int(fs["image_height"], source, "image_height")};
  } else if (!fs["image_size"].empty()) {
    const auto n = fs["image_size"];
    if (!n.isSeq() || n.size() != 2) throw InputError(source, "field 'image_size' must be [width, height]");
    size = {positive_int(n[0], source, "image_size[0]"), positive_int(n[1], source, "image_size[1]")};
  } else {
    // Files written by older tools (e.g. OpenCV's aruco tutorial) carry no size: the principal
    // point is then taken as the image centre.
    size = {static_cast<int>(std::lround(2 * k(0, 2) + 1)), static_cast<int>(std::lround(2 * k(1, 2) + 1))};
    if (size.width <= 0 || size.height <= 0)
      throw InputError(source, "no image_width/image_height and the principal point gives no positive size");
  }
  std::string name = "camera";
  if (fs["name"].isString()) name = static_cast<std::string>(fs["name"]);
  // OpenCV's writer takes a value starting with a bracket for the start or end of a structure, so
  // such a name could not be written back (found by vision_camera_fuzzer: an OpenCV assertion).
  if (!name.empty() && std::string_view("{}[]").find(name.front()) != std::string_view::npos)
    throw InputError(source, "field 'name': a name that does not start with {, }, [ or ]");
  CameraModel cam(name, size, k, dist);
  if (!fs["time_offset_s"].empty()) {
    if (!fs["time_offset_s"].isReal() && !fs["time_offset_s"].isInt())
      throw InputError(source, "field 'time_offset_s' must be a number of seconds");
    cam.set_time_offset_s(static_cast<double>(fs["time_offset_s"]));
  }
  Mounting m;
  if (!fs["ptu_pivot_body_m"].empty()) m.ptu_pivot_body_m = vector3(fs["ptu_pivot_body_m"], source, "ptu_pivot_body_m");
  if (!fs["camera_offset_ptu_m"].empty())
    m.camera_offset_ptu_m = vector3(fs["camera_offset_ptu_m"], source, "camera_offset_ptu_m");
  if (!fs["camera_to_ptu"].empty()) {
    m.camera_to_ptu = matrix3(fs["camera_to_ptu"], source, "camera_to_ptu");
    const cv::Matx33d e = m.camera_to_ptu.t() * m.camera_to_ptu - cv::Matx33d::eye();
    if (cv::norm(e) > 1e-6 || cv::determinant(m.camera_to_ptu) < 0)
      throw InputError(source, "field 'camera_to_ptu' must be a rotation matrix (orthonormal, determinant +1)");
  }
  cam.set_mounting(m);
  return cam;
}

}  // namespace

CameraModel parse_camera_yaml(const std::string& text, const std::string& source) {
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML))
      throw InputError(source, "not an OpenCV FileStorage YAML file");
  } catch (const cv::Exception& e) {
    throw InputError(source, "not an OpenCV FileStorage YAML file (" + e.msg + ")");
  } catch (const std::exception& e) {
    // OpenCV's YAML parser lets standard exceptions out too (std::length_error on some malformed
    // scalars, found by vision_camera_fuzzer).
    throw InputError(source, std::string("not an OpenCV FileStorage YAML file (") + e.what() + ")");
  }
  try {
    return from_storage(fs, source);
  } catch (const InputError&) {
    throw;
  } catch (const cv::Exception& e) {
    throw InputError(source, "malformed camera file (" + e.msg + ")");
  } catch (const std::exception& e) {
    throw InputError(source, std::string("malformed camera file (") + e.what() + ")");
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
