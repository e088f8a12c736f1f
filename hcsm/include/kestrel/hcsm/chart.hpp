// Loading SCXML 1.0 documents into an immutable Chart. The loader validates everything up front —
// unknown elements and attributes, duplicate or missing ids, bad targets and initial states, history
// misuse, native-datamodel expressions that do not parse or name unknown things — and reports the
// first problem as LoadError "file:line:col: message". A Chart is shareable: any number of
// Interpreters (on any threads) can run one Chart.
//
// Files a chart names (<data src>, <script src>, <invoke src>/srcexpr) are read only from inside the
// chart's own folder or the folders the user allows (LoadOptions::allowed_roots), after resolving
// "..", symbolic links and "file:" prefixes; only regular files, and at most
// LoadOptions::max_file_bytes each.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"

namespace kestrel::hcsm {

class HostBindings;

/// A chart, script, bindings file or referenced file that is not what was expected. An InputError
/// (the CLI's one catch, exit status 2); `line` is inherited, `col` and `message` mirror
/// `column` and `expected` for the interpreter's own callers.
struct LoadError : core::InputError {
  LoadError(std::string file_, int line_, int col_, const std::string& message);
  std::string file;
  int col;
  std::string message;  // without the location prefix
};

struct LoadOptions {
  /// Names the native ("kestrel") datamodel may call or read; may be null. Ignored by other datamodels.
  const HostBindings* bindings = nullptr;
  /// Folders besides the chart's own that its src attributes may read from (absolute or relative to
  /// the working directory). A file outside them is a LoadError (or error.execution at run time).
  std::vector<std::filesystem::path> allowed_roots;
  /// Largest file a src attribute (or an invoked chart) may be; larger, or not a regular file
  /// (a device, a FIFO, a folder), is refused. The chart file given to load_chart is held to it too.
  std::uintmax_t max_file_bytes = 16u << 20;
};

namespace detail {
struct Model;
}

/// A lint finding from check(): not an error, but probably a mistake.
struct LintWarning {
  int line = 0;
  int col = 0;
  std::string message;
  /// A finding that makes the chart unusable as it is (an <invoke> that reaches its own chart again:
  /// unbounded recursion, cut at run time by InterpreterOptions::max_invoke_depth).
  bool error = false;
};

class Chart {
 public:
  explicit Chart(std::unique_ptr<detail::Model> model);
  ~Chart();
  Chart(const Chart&) = delete;
  Chart& operator=(const Chart&) = delete;

  /// The <scxml name> attribute (may be empty), datamodel name ("null", "ecmascript", "kestrel").
  const std::string& name() const;
  const std::string& datamodel() const;
  const std::string& source_name() const;
  /// Every state id in document order (including generated ids of anonymous states).
  std::vector<std::string> state_ids() const;
  /// Lint: unreachable states, transitions that can never fire (shadowed), <invoke src> recursion
  /// (the invoked charts are loaded with this chart's options to follow their own invokes).
  std::vector<LintWarning> lint() const;

  const detail::Model& model() const { return *model_; }

 private:
  std::unique_ptr<detail::Model> model_;
};

std::shared_ptr<const Chart> load_chart(const std::filesystem::path& file, const LoadOptions& = {});
std::shared_ptr<const Chart> load_chart_text(std::string_view xml, std::string source_name,
                                             const LoadOptions& = {});

}  // namespace kestrel::hcsm
