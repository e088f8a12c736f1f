// Camera files: OpenCV FileStorage YAML written by OpenCV's own tools (the aruco tutorial's
// calibrations in shared data) and by Kestrel, round trips with the mounting, and the errors a bad
// file gets (core::InputError naming the file and the field).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {
namespace {

std::string shared(const std::string& name) { return std::string(KESTREL_SHARED_DATA) + "/" + name; }

std::string temp_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(KESTREL_BINARY_DIR) / "tests" / "vision" / "tmp";
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(CameraYaml, ReadsOpenCvCalibrationFiles) {
  const auto charuco = read_camera_yaml(shared("aruco/tutorial_camera_charuco.yml"));
  EXPECT_EQ(charuco.image_size(), cv::Size(640, 480));
  EXPECT_NEAR(charuco.camera_matrix()(0, 0), 452.51072219637672, 1e-9);
  ASSERT_EQ(charuco.distortion().size(), 5u);
  EXPECT_NEAR(charuco.distortion()[4], 2.9542589406810080, 1e-12);
  // No image size in this one: the principal point is taken as the centre.
  const auto params = read_camera_yaml(shared("aruco/tutorial_camera_params.yml"));
  EXPECT_NEAR(params.camera_matrix()(1, 2), 260.908, 1e-9);
  EXPECT_EQ(params.image_size(), cv::Size(649, 523));
}

TEST(CameraYaml, RoundTripKeepsMountingAndOffset) {
  CameraModel cam("colour", {768, 576}, cv::Matx33d(810, 0, 380, 0, 812, 290, 0, 0, 1), {-0.12, 0.03, 0.001, 0.002, -0.004});
  cam.set_time_offset_s(0.04);
  Mounting m;
  m.ptu_pivot_body_m = {0.3, 0, 0.6};
  m.camera_offset_ptu_m = {0, 0.12, 0.05};
  m.camera_to_ptu = nominal_camera_to_ptu() * cv::Matx33d(1, 0, 0, 0, std::cos(0.01), -std::sin(0.01), 0, std::sin(0.01), std::cos(0.01));
  cam.set_mounting(m);
  const auto path = temp_file("colour.yaml", "");
  write_camera_yaml(path, cam);
  const auto back = read_camera_yaml(path);
  EXPECT_EQ(back.name(), "colour");
  EXPECT_EQ(back.image_size(), cam.image_size());
  EXPECT_EQ(back.distortion(), cam.distortion());
  EXPECT_DOUBLE_EQ(back.time_offset_s(), 0.04);
  EXPECT_LT(cv::norm(back.camera_matrix() - cam.camera_matrix()), 1e-12);
  EXPECT_LT(cv::norm(back.mounting().camera_to_ptu - m.camera_to_ptu), 1e-12);
  EXPECT_LT(cv::norm(back.mounting().camera_offset_ptu_m - m.camera_offset_ptu_m), 1e-12);
}

std::string expect_input_error(const std::string& name, const std::string& text) {
  const auto path = temp_file(name, text);
  try {
    read_camera_yaml(path);
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, path);
    return e.expected;
  }
  ADD_FAILURE() << name << ": no InputError";
  return {};
}

TEST(CameraYaml, BadFilesNameTheField) {
  const std::string k = "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n";
  EXPECT_NE(expect_input_error("k2x3.yaml",
                               "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 2\n  cols: 3\n  dt: d\n  data: [1,0,0,0,1,0]\n")
                .find("'camera_matrix' must be a 3x3 matrix, got 2x3"),
            std::string::npos);
  EXPECT_NE(expect_input_error("d3.yaml", "%YAML:1.0\n" + k +
                                              "distortion_coefficients: !!opencv-matrix\n  rows: 1\n  cols: 3\n  dt: d\n  data: [0.1, 0.2, 0.3]\n")
                .find("must have 4, 5 or 8 values"),
            std::string::npos);
  EXPECT_NE(expect_input_error("d2x2.yaml", "%YAML:1.0\n" + k +
                                                "distortion_coefficients: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [0.1, 0.2, 0.3, 0.4]\n")
                .find("one row or one column, got 2x2"),
            std::string::npos);
  EXPECT_NE(expect_input_error("nok.yaml", "%YAML:1.0\nimage_width: 640\n").find("missing field 'camera_matrix'"), std::string::npos);
  EXPECT_NE(expect_input_error("w0.yaml", "%YAML:1.0\n" + k + "image_width: 0\nimage_height: 480\n").find("image_width"),
            std::string::npos);
  EXPECT_NE(expect_input_error("rot.yaml", "%YAML:1.0\n" + k +
                                               "camera_to_ptu: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [2,0,0,0,1,0,0,0,1]\n")
                .find("rotation matrix"),
            std::string::npos);
  // A matrix claiming a billion elements (found by vision_camera_fuzzer: OpenCV allocated them before
  // reading the data) is refused before anything is allocated, as is data shorter than rows x cols.
  EXPECT_NE(expect_input_error("huge.yaml", "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 40000\n  cols: 40000\n  dt: d\n  data: [1]\n")
                .find("at most 16 values whose data holds rows x cols of them, got 40000x40000 with 1 values"),
            std::string::npos);
  EXPECT_NE(expect_input_error("short.yaml", "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n  data: [1, 2]\n")
                .find("got 3x3 with 2 values"),
            std::string::npos);
  // Inputs on which OpenCV's YAML parser throws standard exceptions (std::length_error), found by
  // vision_camera_fuzzer: bad input like any other, not a crash.
  EXPECT_FALSE(expect_input_error("odd.yaml", "%YAML:1.0\n---\nimage_width: 640\nimage_height: 512\ncamera_matrix: !!opencv-matrix\n"
                                               "   rows:\xdf 2\n   cols: 3\n   dt: d\n   data: [ 690., 0., 319.5, 0., 690., 255.5 ]\n")
                   .empty());
  EXPECT_NE(expect_input_error("bracket.yaml", "%YAML:1.0\nname: \"}\"\n" + k).find("field 'name'"), std::string::npos);
  EXPECT_NE(expect_input_error("garbage.yaml", "%YAML:1.0\n: [ {\n").find("YAML"), std::string::npos);
  EXPECT_THROW(read_camera_yaml("/nonexistent/none.yaml"), core::InputError);
}

}  // namespace
}  // namespace kestrel::vision
