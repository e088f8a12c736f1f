// Loading SCXML 1.0 documents into an immutable Chart. The loader validates everything up front —
// unknown elements and attributes, duplicate or missing ids, bad targets and initial states, history
// misuse, native-datamodel expressions that do not parse or name unknown things — and reports the
// first problem as LoadError "file:line:col: message". A Chart is shareable: any number of
// Interpreters (on any threads) can run one Chart.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kestrel::hcsm {

class HostBindings;

struct LoadError : std::runtime_error {
  LoadError(std::string file_, int line_, int col_, const std::string& message);
  std::string file;
  int line;
  int col;
  std::string message;  // without the location prefix
};

struct LoadOptions {
  /// Names the native ("kestrel") datamodel may call or read; may be null. Ignored by other datamodels.
  const HostBindings* bindings = nullptr;
};

namespace detail {
struct Model;
}

/// A lint finding from check(): not an error, but probably a mistake.
struct LintWarning {
  int line = 0;
  int col = 0;
  std::string message;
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
  /// Lint: unreachable states, transitions that can never fire (shadowed), events nothing raises.
  std::vector<LintWarning> lint() const;

  const detail::Model& model() const { return *model_; }

 private:
  std::unique_ptr<detail::Model> model_;
};

std::shared_ptr<const Chart> load_chart(const std::filesystem::path& file, const LoadOptions& = {});
std::shared_ptr<const Chart> load_chart_text(std::string_view xml, std::string source_name,
                                             const LoadOptions& = {});

}  // namespace kestrel::hcsm
