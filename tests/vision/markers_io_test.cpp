// The frames, JSON lines and overlays of `kestrel vision markers`: a video of rendered markers
// written in the test's folder reads back frame by frame (named FILE#N) with both markers found in
// each; a truncated copy is refused naming the file and the frames announced; a non-image, a
// missing file and a truncated JPEG are refused; the JSON line has the contract's fields.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "kestrel/core/input_error.hpp"
#include "kestrel/vision/markers.hpp"
#include "kestrel/vision/markers_io.hpp"
#include "kestrel/vision/markers_render.hpp"

namespace kestrel::vision {
namespace {

namespace fs = std::filesystem;

const CameraModel kCam("io", {320, 240}, cv::Matx33d(300, 0, 159.5, 0, 300, 119.5, 0, 0, 1));

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / "kestrel_markers_io";
  fs::create_directories(d);
  return d;
}

fs::path write_video(int frames) {
  const auto dict = MarkerDictionary::by_name("DICT_4X4_50");
  cv::Vec3d rv;
  cv::Rodrigues(cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1), rv);
  const std::vector<MapMarker> m{{3, 0.1, rv, {-0.09, 0, 0}}, {8, 0.1, rv, {0.09, 0, 0}}};
  const fs::path p = temp_dir() / "clip.avi";
  cv::VideoWriter w(p.string(), cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10, kCam.image_size(), false);
  EXPECT_TRUE(w.isOpened());
  for (int i = 0; i < frames; ++i) {
    MarkerRenderOptions opt;
    opt.seed = static_cast<std::uint64_t>(i + 7);
    w.write(render_markers(kCam, {0, 0.05 * i, 0}, {0, 0, 0.6 + 0.02 * i}, dict, m, opt));
  }
  return p;
}

TEST(MarkersIo, VideoFramesReadBackWithTheirMarkers) {
  const fs::path video = write_video(6);
  const MarkerDetector det(MarkerDictionary::by_name("DICT_4X4_50"), 0.1);
  MarkerFrames frames({video});
  cv::Mat grey;
  std::string name;
  int n = 0;
  while (frames.next(grey, name)) {
    EXPECT_EQ(name, "clip.avi#" + std::to_string(n));
    EXPECT_EQ(grey.type(), CV_8UC1);
    const auto obs = det.detect(grey, kCam);
    ASSERT_EQ(obs.size(), 2u) << name;
    EXPECT_EQ(obs[0].id, 3);
    EXPECT_EQ(obs[1].id, 8);
    EXPECT_NEAR(cv::norm(obs[0].best.tvec - obs[1].best.tvec), 0.18, 0.004);  // the markers 0.18 m apart
    ++n;
  }
  EXPECT_EQ(n, 6);
}

TEST(MarkersIo, TruncatedVideoIsRefused) {
  const fs::path video = write_video(8);
  std::ifstream in(video, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path cut = temp_dir() / "cut.avi";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  MarkerFrames frames({cut});
  cv::Mat grey;
  std::string name;
  try {
    while (frames.next(grey, name)) {
    }
    FAIL() << "a truncated video was read to its end";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.source, cut.string());
    EXPECT_NE(e.expected.find("the 8 frames its header announces"), std::string::npos) << e.what();
  }
}

TEST(MarkersIo, NonImagesAndMissingFilesAreRefused) {
  const fs::path text = temp_dir() / "notes.txt";
  std::ofstream(text) << "hello";
  cv::Mat grey;
  std::string name;
  MarkerFrames a({text});
  EXPECT_THROW(a.next(grey, name), core::InputError);
  MarkerFrames b({temp_dir() / "missing.png"});
  EXPECT_THROW(b.next(grey, name), core::InputError);
  const fs::path png = temp_dir() / "frame.png";
  cv::imwrite(png.string(), cv::Mat(40, 60, CV_8UC1, cv::Scalar(90)));
  std::ifstream in(png, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const fs::path cut = temp_dir() / "cut.png";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 12);  // IEND gone
  MarkerFrames c({png, cut});
  ASSERT_TRUE(c.next(grey, name));
  EXPECT_EQ(name, "frame.png");
  EXPECT_EQ(grey.size(), cv::Size(60, 40));
  EXPECT_THROW(c.next(grey, name), core::InputError);
}

TEST(MarkersIo, JsonLineAndOverlay) {
  MarkerObservation o;
  o.id = 12;
  o.corners = {cv::Point2f(10.25f, 20.5f), cv::Point2f(30, 20), cv::Point2f(30, 40), cv::Point2f(10, 40)};
  o.best.rvec = {3.1, 0.01, -0.02};
  o.best.tvec = {0.1, -0.2, 1.234567891};
  o.best.reprojection_px = 0.123456;
  const auto j = nlohmann::json::parse(markers_json_line("a.png", {o}));
  EXPECT_EQ(j["image"], "a.png");
  ASSERT_EQ(j["markers"].size(), 1u);
  const auto& m = j["markers"][0];
  EXPECT_EQ(m["id"], 12);
  ASSERT_EQ(m["corners"].size(), 4u);
  EXPECT_DOUBLE_EQ(m["corners"][0][0].get<double>(), 10.25);
  EXPECT_DOUBLE_EQ(m["tvec"][2].get<double>(), 1.234568);
  EXPECT_DOUBLE_EQ(m["reprojection_px"].get<double>(), 0.1235);
  EXPECT_EQ(m["rvec"].size(), 3u);
  const cv::Mat grey(240, 320, CV_8UC1, cv::Scalar(100));
  const cv::Mat ov = draw_markers(grey, {o}, kCam, 0.1);
  EXPECT_EQ(ov.type(), CV_8UC3);
  EXPECT_GT(cv::norm(ov, cv::Mat(240, 320, CV_8UC3, cv::Scalar(100, 100, 100))), 0);
}

}  // namespace
}  // namespace kestrel::vision
