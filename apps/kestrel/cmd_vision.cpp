// kestrel vision <verb>: the vision services on the command line. This file holds the verb table and
// `detect` (thermal frames -> people and vehicle detections as JSON lines, docs/VISION.md):
//   kestrel vision detect --thermal PATH... [--meta META.csv] --out DETECTIONS.jsonl
//                         [--method learned|thesis] [--colour DIR] [--overlay DIR] [--model STEM]
// The geometry verbs (calibrate, geolocate, render) and markers join the table from their own files.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/vision/detect_learned.hpp"
#include "kestrel/vision/detect_thesis.hpp"
#include "kestrel/vision/image_io.hpp"
#include "kestrel/vision/overlay.hpp"

namespace kestrel::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDetectUsage =
    "usage: kestrel vision detect --thermal PATH... [--meta META.csv] --out DETECTIONS.jsonl\n"
    "                             [--method learned|thesis] [--colour DIR] [--overlay DIR] [--model STEM]\n"
    "                             [--contrast PERSON,CAR]\n"
    "  PATH: thermal image files (.jpg/.png; FLIR radiometric JPEGs read in degrees C) or folders of them\n"
    "  META.csv: columns image,altitude_m,tilt_deg (tilt from the horizontal, 90 = straight down)\n"
    "  --method: learned (default: the small CNN, calibrated scores) or thesis (blobs + ellipse filter\n"
    "            sized by altitude + Haar confirmation on the colour frame)\n"
    "  --colour DIR: colour frames with the thermal frames' file names (thesis method's confirmation)\n"
    "  --overlay DIR: one PNG per frame with the detections drawn\n"
    "  --model STEM: STEM.onnx + STEM.json instead of the committed HIT-UAV model\n"
    "  --contrast PERSON,CAR: the thesis method's 8-bit local-contrast thresholds (default: chosen on val)\n"
    "output: one JSON line per image in input order; stderr ends with the frames per second\n"
    "exit status: 0 ok, 1 failed, 2 bad usage or input\n";

bool is_image_name(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".jpg" || ext == ".jpeg" || ext == ".png";
}

// Files in the order given; a folder contributes its .jpg/.png files sorted by name.
std::vector<fs::path> expand_inputs(const std::vector<std::string>& paths) {
  std::vector<fs::path> out;
  for (const auto& p : paths) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> in_dir;
      for (const auto& e : fs::directory_iterator(p))
        if (e.is_regular_file() && is_image_name(e.path())) in_dir.push_back(e.path());
      std::sort(in_dir.begin(), in_dir.end());
      if (in_dir.empty()) throw core::InputError(p, "a folder holding .jpg or .png thermal frames");
      out.insert(out.end(), in_dir.begin(), in_dir.end());
    } else if (fs::exists(p, ec)) {
      out.emplace_back(p);
    } else {
      throw core::InputError(p, "an existing thermal image file or folder");
    }
  }
  return out;
}

// --contrast PERSON,CAR: the thesis method's 8-bit local-contrast thresholds (grey levels).
vision::ThesisConfig thesis_config(const Args& a) {
  vision::ThesisConfig c;
  if (auto v = a.get("contrast")) {
    double p = 0, q = 0;
    char comma = 0;
    std::istringstream in(*v);
    if (!(in >> p >> comma >> q) || comma != ',' || !(p > 0) || !(q > 0) || !(in >> std::ws).eof())
      throw UsageError("--contrast: PERSON,CAR grey levels above the local background, e.g. 28,22");
    c.person_contrast = p;
    c.car_contrast = q;
  }
  return c;
}

int cmd_detect(const Words& words) {
  Args a(Words(words.begin() + 1, words.end()), {"thermal", "meta", "out", "method", "colour", "overlay", "model", "contrast"}, {});
  if (a.help()) {
    std::fputs(kDetectUsage, stdout);
    return kExitOk;
  }
  std::vector<std::string> paths = a.all("thermal");
  paths.insert(paths.end(), a.positionals().begin(), a.positionals().end());
  const auto out_path = a.get("out");
  if (paths.empty() || !out_path) throw UsageError(std::string("--thermal and --out are required\n") + kDetectUsage);
  const std::string method = a.get_or("method", "learned");
  if (method != "learned" && method != "thesis") throw UsageError("--method: learned or thesis, got '" + method + "'");

  const std::vector<fs::path> inputs = expand_inputs(paths);
  std::map<std::string, vision::FrameMeta> meta;
  if (auto m = a.get("meta")) {
    meta = vision::read_meta_csv(*m);
    std::set<std::string> names;
    for (const auto& p : inputs) names.insert(p.filename().string());
    for (const auto& [name, fm] : meta)
      if (!names.count(name))
        throw core::InputError(*m, fm.line, 1, "column image: one of the --thermal frames; no frame '" + name + "' was given");
  }
  std::unique_ptr<vision::Detector> det;
  if (method == "learned")
    det = a.get("model") ? vision::make_learned_detector(fs::path(*a.get("model")))
                         : vision::make_learned_detector(vision::LearnedDetectorConfig{cli::model_dir()});
  else
    det = vision::make_thesis_detector(thesis_config(a));
  const auto colour_dir = a.get("colour");
  const auto overlay_dir = a.get("overlay");
  if (overlay_dir) fs::create_directories(*overlay_dir);

  core::AtomicFile out(*out_path);
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  clock::duration detecting{};
  std::size_t n_det = 0;
  for (const auto& p : inputs) {
    const vision::ThermalFrame frame = vision::read_thermal(p);
    const std::string name = p.filename().string();
    std::optional<vision::FrameMeta> fm;
    if (auto it = meta.find(name); it != meta.end()) fm = it->second;
    cv::Mat colour;
    if (colour_dir && fs::exists(fs::path(*colour_dir) / name))
      colour = vision::read_image8(fs::path(*colour_dir) / name, false);
    const auto d0 = clock::now();
    const std::vector<vision::Detection> dets = det->detect(frame, fm, colour);
    detecting += clock::now() - d0;
    nlohmann::json line = {{"image", name}, {"detections", nlohmann::json::array()}};
    for (const auto& d : dets)
      line["detections"].push_back({{"class", vision::class_name(d.cls)},
                                    {"box", {d.box.xmin, d.box.ymin, d.box.xmax, d.box.ymax}},
                                    {"score", std::round(d.score * 1e4) / 1e4}});
    out.write(line.dump() + "\n");
    n_det += dets.size();
    if (overlay_dir)
      vision::write_png_atomic(fs::path(*overlay_dir) / (p.stem().string() + ".png"),
                               vision::draw_detections(frame.grey8, dets));
  }
  out.commit();
  const double total_s = std::chrono::duration<double>(clock::now() - t0).count();
  const double det_s = std::chrono::duration<double>(detecting).count();
  std::fprintf(stderr, "kestrel vision detect: %zu frames, %zu detections (%s method) -> %s\n", inputs.size(), n_det,
               det->name().c_str(), out_path->c_str());
  std::fprintf(stderr, "detection only: %.1f frames/s\n", det_s > 0 ? inputs.size() / det_s : 0.0);
  std::fprintf(stderr, "%.1f frames/s\n", total_s > 0 ? inputs.size() / total_s : 0.0);
  return kExitOk;
}

struct Verb {
  const char* name;
  int (*run)(const Words&);
  const char* summary;
};

// The geometry verbs (cmd_vision_geo.cpp) take the words after the verb.
int after_verb(int (*run)(const Words&), const Words& words) {
  return run(Words(words.begin() + 1, words.end()));
}
int cmd_calibrate(const Words& w) { return after_verb(vision_calibrate, w); }
int cmd_geolocate(const Words& w) { return after_verb(vision_geolocate, w); }
int cmd_render(const Words& w) { return after_verb(vision_render, w); }
int cmd_markers(const Words& w) { return after_verb(vision_markers, w); }

constexpr Verb kVerbs[] = {
    {"detect", cmd_detect, "people and vehicles in thermal frames -> DETECTIONS.jsonl"},
    {"calibrate", cmd_calibrate, "chessboard / circle-grid calibration -> camera YAML"},
    {"geolocate", cmd_geolocate, "pixels -> ground positions with 95 % error ellipses"},
    {"render", cmd_render, "synthetic colour and thermal frames of a scene, or calibration views"},
    {"markers", cmd_markers, "ArUco / AprilTag markers and their poses in images or video -> MARKERS.jsonl"},
};

void usage(std::FILE* f) {
  std::fputs("usage: kestrel vision <verb> [options]   (kestrel vision <verb> --help)\n\nverbs:\n", f);
  for (const auto& v : kVerbs) std::fprintf(f, "  %-10s %s\n", v.name, v.summary);
}

}  // namespace

int cmd_vision(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h") {
    usage(words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  for (const auto& v : kVerbs)
    if (words[0] == v.name) return v.run(words);
  std::string names;
  for (const auto& v : kVerbs) names += std::string(names.empty() ? "" : ", ") + v.name;
  throw UsageError("unknown verb '" + words[0] + "' (" + names + ")");
}

}  // namespace kestrel::cli
