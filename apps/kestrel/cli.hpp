// Small command-line toolkit shared by every `kestrel <area> <verb>` command: an argument reader
// that reports bad usage as `UsageError` (exit status 2), an `InputError` for bad input files
// (exit 2, message names file:line), and a progress line that only draws on a terminal.
#pragma once

#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"

namespace kestrel::cli {

/// Exit statuses shared by all commands.
inline constexpr int kExitOk = 0;
inline constexpr int kExitJobFailed = 1;
inline constexpr int kExitBadInput = 2;

/// Bad command-line usage: unknown option, missing value, wrong count of positionals.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Bad input file content; the message already names file, line and what was expected. New code
/// throws core::InputError (source, line, column, expected); this one takes a finished message.
struct InputError : core::InputError {
  explicit InputError(const std::string& message) : core::InputError("", message) {}
  const char* what() const noexcept override { return expected.c_str(); }
};

/// Parses `--name value`, `--name=value`, `--flag` and positionals against a declared option set.
class Args {
 public:
  /// `value_options` take a value; `flag_options` do not. Names without the leading dashes.
  /// A repeated value option accumulates (see `all`). Throws UsageError on anything undeclared.
  Args(const std::vector<std::string>& argv, std::vector<std::string> value_options,
       std::vector<std::string> flag_options);

  bool flag(std::string_view name) const;
  std::optional<std::string> get(std::string_view name) const;
  std::string get_or(std::string_view name, std::string fallback) const;
  /// Every value given for a repeatable option, in order.
  std::vector<std::string> all(std::string_view name) const;
  double number(std::string_view name, double fallback) const;  // UsageError when not a number
  const std::vector<std::string>& positionals() const { return positionals_; }
  bool help() const { return flag("help"); }

 private:
  std::map<std::string, std::vector<std::string>, std::less<>> values_;
  std::vector<std::string> positionals_;
};

/// Kestrel's shared files (charts, examples, models): `<prefix>/share/kestrel` of an installed tree, found
/// from the running binary (/proc/self/exe's folder `../share/kestrel`); in a build tree, where that
/// folder does not exist, the source tree (KESTREL_SOURCE_DIR) is the fallback.
std::filesystem::path share_dir();
/// Whether share_dir() is an installed tree (charts flat in charts/) rather than the source tree.
bool installed();
/// A shipped chart by file name: `<share>/charts/NAME` installed; kernel/charts/NAME or
/// tasks/charts/NAME in the source tree.
std::filesystem::path chart_path(std::string_view name);
/// The folder of the vision models (the learned detector's STEM.onnx + STEM.json):
/// `<share>/models` installed; vision/models in the source tree.
std::filesystem::path model_dir();
/// A random token of 32 hex digits (from std::random_device), for servers that need one.
std::string random_token();
/// Kestrel's version (the project version of the top-level CMakeLists.txt).
const char* version();

/// A live status line on stderr when stdout is a terminal; silent otherwise.
class Progress {
 public:
  explicit Progress(std::string label);
  ~Progress();
  /// fraction in [0,1]; `status` is a short text shown after the bar.
  void update(double fraction, std::string_view status = {});
  void finish();

 private:
  std::string label_;
  bool enabled_;
  bool finished_ = false;
  int last_permille_ = -1;
};

}  // namespace kestrel::cli
