// The learned thermal detector: a small CenterNet-style fully-convolutional net (trained by
// scripts/vision/train_detector.py on HIT-UAV's train split, chosen on its val split) run through
// OpenCV's dnn module on one thread. The net gives per-class centre logits and box regressions at
// stride 4; peaks (3x3 local maxima) become detections whose scores are calibrated probabilities
// (per-class Platt scaling fitted on val) kept at the per-class operating threshold chosen on val.
// Model and calibration live side by side: STEM.onnx and STEM.json (vision/models/).
#pragma once

#include <filesystem>
#include <memory>

#include "kestrel/vision/detection.hpp"

namespace kestrel::vision {

/// The committed model's stem (vision/models/hituav_centernet), for the CLI's default.
std::filesystem::path default_model_stem();

/// Loads STEM.onnx and STEM.json. Throws core::InputError naming the file when either is missing
/// or malformed. `threshold_scale` multiplies every class's operating threshold (1 = as chosen).
std::unique_ptr<Detector> make_learned_detector(const std::filesystem::path& stem = default_model_stem(),
                                                double threshold_scale = 1.0);

}  // namespace kestrel::vision
