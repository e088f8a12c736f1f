// kestrel vision markers: fiducial markers (ArUco, AprilTag) in images or videos -> one JSON line per
// frame with every marker's corners and pose (the contract of issue 17), overlays on request, and
// optionally the marker map built over the frames, optimised and saved.
#include <cstdio>
#include <filesystem>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/marker_map.hpp"
#include "kestrel/vision/markers.hpp"
#include "kestrel/vision/markers_io.hpp"
#include "kestrel/vision/overlay.hpp"

namespace kestrel::cli {

namespace {

namespace fs = std::filesystem;

constexpr const char* kMarkersUsage =
    "usage: kestrel vision markers INPUT... --camera CALIB.yml --dict NAME --size-m S --out MARKERS.jsonl\n"
    "                              [--overlay DIR] [--map-out MAP.json] [--downscale F]\n"
    "  INPUT: PNG/JPEG images, or videos (AVI, MP4, MKV, ... through OpenCV/FFmpeg; frames named FILE#N)\n"
    "  CALIB.yml: OpenCV camera YAML (camera_matrix 3x3, distortion_coefficients 4/5/8 values)\n"
    "  NAME: an OpenCV dictionary (DICT_6X6_250, DICT_APRILTAG_36h11, ...) or a custom dictionary .yml\n"
    "  S: the side of the marker's black square in metres\n"
    "  MARKERS.jsonl: {\"image\", \"markers\": [{\"id\", \"corners\": [[x, y] x 4], \"rvec\", \"tvec\",\n"
    "                 \"reprojection_px\", \"ambiguous\"}]} per frame (pose: marker frame -> camera frame)\n"
    "  --overlay DIR: each frame as DIR/<name>.png with outlines, ids and pose axes\n"
    "  --map-out MAP.json: the marker map built over the frames (in order) and optimised\n"
    "  --downscale F: detect on the frame shrunk by F, corners refined at full resolution (ArUco)\n"
    "exit status: 0 ok, 2 bad usage or input\n";

vision::MarkerDictionary dictionary(const std::string& name) {
  const fs::path p(name);
  const std::string ext = p.extension().string();
  if (ext == ".yml" || ext == ".yaml") return vision::MarkerDictionary::from_file(name);
  return vision::MarkerDictionary::by_name(name);
}

std::string overlay_name(const std::string& frame) {
  std::string s = frame;
  for (char& c : s)
    if (c == '#' || c == '/') c = '_';
  const fs::path p(s);
  return (p.has_extension() && frame.find('#') == std::string::npos ? p.stem().string() : s) + ".png";
}

}  // namespace

int vision_markers(const Words& words) {
  Args a(words, {"camera", "dict", "size-m", "out", "overlay", "map-out", "downscale"}, {});
  if (a.help()) {
    std::fputs(kMarkersUsage, stdout);
    return kExitOk;
  }
  const auto camera_path = a.get("camera"), dict_name = a.get("dict"), out_path = a.get("out");
  if (a.positionals().empty() || !camera_path || !dict_name || !a.get("size-m") || !out_path)
    throw UsageError(std::string("INPUT..., --camera, --dict, --size-m and --out are required\n") + kMarkersUsage);
  const double size_m = a.number("size-m", 0);
  if (!(size_m > 0) || size_m > 100) throw UsageError("--size-m: the marker's side in metres, > 0 and <= 100");
  vision::MarkerDetector::Options opt;
  opt.downscale = a.number("downscale", 1);
  if (!(opt.downscale >= 1) || opt.downscale > 8) throw UsageError("--downscale: a factor from 1 to 8");
  const vision::CameraModel camera = vision::read_camera_yaml(*camera_path);
  const vision::MarkerDictionary dict = dictionary(*dict_name);
  const vision::MarkerDetector detector(dict, size_m, opt);
  const auto overlay_dir = a.get("overlay");
  if (overlay_dir) fs::create_directories(*overlay_dir);
  std::vector<fs::path> inputs(a.positionals().begin(), a.positionals().end());
  vision::MarkerFrames frames(inputs);
  std::optional<vision::MarkerMap> map;
  if (a.get("map-out")) map.emplace(dict.name, size_m);

  core::AtomicFile out(*out_path);
  cv::Mat grey;
  std::string name;
  size_t n_frames = 0, n_markers = 0;
  while (frames.next(grey, name)) {
    const auto obs = detector.detect(grey, camera);
    out.write(vision::markers_json_line(name, obs) + "\n");
    ++n_frames;
    n_markers += obs.size();
    if (map) map->add_frame(obs, camera);
    if (overlay_dir)
      vision::write_png_atomic(fs::path(*overlay_dir) / overlay_name(name), vision::draw_markers(grey, obs, camera, size_m));
  }
  out.commit();
  std::fprintf(stderr, "kestrel vision markers: %zu frame(s), %zu marker(s) (%s) -> %s\n", n_frames, n_markers,
               dict.name.c_str(), out_path->c_str());
  if (map) {
    if (map->markers().empty()) throw core::InputError(*a.get("map-out"), "a map needs at least one marker seen unambiguously; none was");
    const auto rep = map->optimise();
    map->save(*a.get("map-out"));
    std::fprintf(stderr, "marker map: %zu marker(s) from %d frame(s), reprojection %.3f -> %.3f px -> %s\n",
                 map->markers().size(), rep.frames, rep.initial_rms_px, rep.final_rms_px, a.get("map-out")->c_str());
  }
  return kExitOk;
}

}  // namespace kestrel::cli
