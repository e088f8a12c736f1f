// The learned thermal detector: a small CenterNet-style fully-convolutional net (trained by
// scripts/vision/train_detector.py on HIT-UAV's train split, chosen on its val split) run through
// OpenCV's dnn module on one thread. The net gives per-class centre logits and box regressions at
// the stride STEM.json names (8 for the shipped net); peaks (3x3 local maxima) become detections whose scores are calibrated probabilities
// (per-class Platt scaling fitted on val) kept at the per-class operating threshold chosen on val.
// Model and calibration live side by side: STEM.onnx and STEM.json. The library compiles in no
// location: the caller names the model folder (the CLI: <prefix>/share/kestrel/models installed,
// vision/models in the source tree).
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "kestrel/vision/detection.hpp"

namespace kestrel::vision {

/// Where the learned detector's files are and how strict it is.
struct LearnedDetectorConfig {
  /// The folder holding MODEL.onnx and MODEL.json (the committed one: vision/models, installed to
  /// share/kestrel/models).
  std::filesystem::path model_dir;
  /// The model's file stem inside model_dir.
  std::string model = "hituav_centernet";
  /// Multiplies every class's operating threshold (1 = as chosen on val).
  double threshold_scale = 1.0;
  /// model_dir / model: the path without .onnx/.json.
  std::filesystem::path stem() const { return model_dir / model; }
};

/// Loads config.stem() + ".onnx" and ".json". Throws core::InputError naming the file when either
/// is missing or malformed.
std::unique_ptr<Detector> make_learned_detector(const LearnedDetectorConfig& config);

/// The same for the files STEM.onnx and STEM.json.
std::unique_ptr<Detector> make_learned_detector(const std::filesystem::path& stem, double threshold_scale = 1.0);

}  // namespace kestrel::vision
