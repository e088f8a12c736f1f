// Golden trace tests ("state-machine trace tests"): every X.scxml in a folder runs with its
// X.events.json (optional: no events) through run_script, and its JSONL trace is compared with
// X.trace.jsonl. `update` rewrites the golden files instead. A failure names the first differing
// step and the keys that differ. A chart with declared bindings (X.bindings.json beside it) runs
// against its scripted host. Charts that live elsewhere (shipped charts) are tested from a folder
// of X.events.json files: X.scxml is then looked up in `chart_dirs`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace kestrel::hcsm {

struct GoldenCase {
  std::string name;         // X
  bool passed = false;
  bool updated = false;
  bool invalid = false;     // the chart or script did not load (message in `report`)
  std::string report;       // readable diff or error
};

/// Throws std::runtime_error when `dir` is not a folder.
std::vector<GoldenCase> run_golden_dir(const std::filesystem::path& dir, bool update,
                                       const std::vector<std::filesystem::path>& chart_dirs = {});

/// The trace JSONL of one chart + script, as the golden files hold it.
std::string golden_trace(const std::filesystem::path& chart, const std::filesystem::path& events);

}  // namespace kestrel::hcsm
