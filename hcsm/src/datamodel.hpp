// The datamodel interface the interpreter runs against: one instance per session. Implementations:
// native (the "kestrel" datamodel, compiled expressions), ecmascript (Duktape) and null.
// Every evaluation failure throws ExecError; the interpreter turns it into error.execution.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "event_rec.hpp"
#include "model.hpp"

namespace kestrel::hcsm::detail {

/// XML content travels between sessions as a one-entry map {kXmlValueKey: text}; the ecmascript
/// datamodel turns it into a DOM, an <invoke> turns it back into a document.
inline constexpr const char* kXmlValueKey = "__kestrel_xml__";
inline const std::string* xml_text(const Value& v) {
  if (!v.is_map() || v.as_map().size() != 1 || v.as_map()[0].first != kXmlValueKey ||
      !v.as_map()[0].second.is_string())
    return nullptr;
  return &v.as_map()[0].second.as_string();
}

struct ExecError : std::runtime_error {
  explicit ExecError(const std::string& m, const char* event_ = "error.execution", std::string sendid_ = {})
      : std::runtime_error(m), event(event_), sendid(std::move(sendid_)) {}
  const char* event;   // error.execution or error.communication
  std::string sendid;  // the failing <send>'s id, if any
  const char* tag = nullptr;  // innermost failing element, filled in on the way out
  int line = 0, col = 0;
};

/// The text of a <data src> file, read under the chart's file access rules (ExecError otherwise).
inline std::string read_data_src(const Model& m, const DataDecl& d) {
  try {
    return read_allowed(m.access, d.src);
  } catch (const std::runtime_error& e) {
    throw ExecError("<data id=\"" + d.id + "\" src>: " + e.what());
  }
}

/// What a datamodel may ask of its session.
struct SessionView {
  const Model* model = nullptr;
  const uint8_t* active = nullptr;  // per state index: in the configuration
  std::string sessionid;
  std::string name;
  std::string http_location;  // BasicHTTP access URI, empty without a processor
  uint64_t script_budget = 1'000'000;  // ECMAScript: loop iterations + calls per evaluation
  uint64_t script_memory_bytes = 64u << 20;  // ECMAScript: heap limit of the session (0: none)
};

class DataModel {
 public:
  virtual ~DataModel() = default;
  /// Creates the variable (unbound); called for every <data> at start.
  virtual void declare(const DataDecl& d) = 0;
  /// Binds the variable to its expr/src/inline value, or to `override` (invoke params) when given.
  virtual void initialize(const DataDecl& d, const Value* override) = 0;
  /// Sets _event for the following evaluations (null before the first event).
  virtual void set_event(const EventRec* e) = 0;
  virtual Value evaluate(const Expr& e) = 0;
  virtual bool condition(const Expr& e) = 0;
  virtual void assign(const Expr& location, const Expr& expr) = 0;
  virtual void assign_value(const Expr& location, const Value& v) = 0;
  virtual void script(const Expr& body) = 0;
  /// <foreach>: a shallow copy of the array's items; throws when `array` is not iterable.
  virtual std::vector<Value> iterate(const Expr& array) = 0;
  /// The value of <content> text (JSON when it parses, else the text).
  virtual Value content_value(const std::string& text) = 0;
  virtual bool is_location(const Expr& location) = 0;
  /// <foreach>: declares `location` when it is a plain name not yet declared (ecmascript).
  virtual void ensure_variable(const Expr&) {}
  virtual std::optional<Value> variable(std::string_view name) const = 0;
};

std::unique_ptr<DataModel> make_native_datamodel(const SessionView& view);
std::unique_ptr<DataModel> make_null_datamodel(const SessionView& view);
std::unique_ptr<DataModel> make_ecma_datamodel(const SessionView& view);

}  // namespace kestrel::hcsm::detail
