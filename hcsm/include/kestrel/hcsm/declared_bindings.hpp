// Declared host bindings: what a chart's host offers it, written down next to the chart so that tools
// without that host — `kestrel hcsm check|dot|run|test` — can load, draw and run the chart. For
// X.scxml the file is X.bindings.json in the same folder (found automatically), e.g.
//
//   {"host": "kestrel::kernel::FlightNode",
//    "functions": {"takeoff": ["alt_m"], "hover": [], "command_failed": ["reason"]},
//    "signals": {"state.alt_m": {"type": "double", "value": 0}, "state.on_ground": {"type": "bool", "value": true}},
//    "events": ["mode.done", "mode.failed", "cmd.*"]}
//
// functions: name -> parameter names (the arity is checked when the chart loads); optional
// {"params": [...], "returns": VALUE} form. signals: name -> type ("double", "bool", "int") and the
// value a scripted run starts with. events: descriptors ("cmd.*" or "cmd" matches "cmd.takeoff") of
// the events the host may send; a scripted event outside them is refused.
//
// A ScriptedHost implements the declaration for a scripted run: each function records its call —
// "takeoff(20)" — and returns its declared value (true by default); each signal holds the value the
// event script last set ("signals": {"state.alt_m": 20}). The runner puts the calls of a macrostep in
// its trace record ("calls"), so a golden trace shows what the chart asked of its host.
#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm {

struct FunctionDecl {
  std::vector<std::string> params;
  Value returns = Value(true);
};

enum class SignalType { Double, Bool, Int };

struct SignalDecl {
  SignalType type = SignalType::Double;
  Value initial;  // of `type`
};

struct BindingsDecl {
  std::string source;  // the file it was read from
  std::string host;    // who implements it (free text)
  std::map<std::string, FunctionDecl, std::less<>> functions;
  std::map<std::string, SignalDecl, std::less<>> signals;
  std::vector<std::string> events;  // descriptors; empty = not declared (anything accepted)
  /// Whether the host may send `event` (always true when no events are declared).
  bool accepts(std::string_view event) const;
};

/// Throws LoadError naming file:line:col (bad JSON, an unknown key, a bad type or value).
BindingsDecl load_bindings_decl(const std::filesystem::path& file);
BindingsDecl parse_bindings_decl(std::string_view json, const std::string& source_name);
/// X.scxml -> X.bindings.json beside it.
std::filesystem::path bindings_file_for(const std::filesystem::path& chart);

/// The declaration as a host: recording functions, settable signals. Not thread-safe; must outlive
/// the charts loaded with bindings().
class ScriptedHost {
 public:
  explicit ScriptedHost(BindingsDecl decl);
  ~ScriptedHost();
  ScriptedHost(const ScriptedHost&) = delete;
  ScriptedHost& operator=(const ScriptedHost&) = delete;

  const BindingsDecl& decl() const { return decl_; }
  const HostBindings& bindings() const { return bindings_; }
  /// Sets a declared signal; throws std::invalid_argument for an unknown name or a value of the
  /// wrong type (an int is accepted for a double).
  void set_signal(std::string_view name, const Value& v);
  /// The calls made since the last take, in order, as "name(arg, ...)" with JSON-like arguments.
  std::vector<std::string> take_calls();

 private:
  BindingsDecl decl_;
  HostBindings bindings_;
  std::map<std::string, double, std::less<>> doubles_;
  std::map<std::string, bool, std::less<>> bools_;
  std::map<std::string, int64_t, std::less<>> ints_;
  std::vector<std::string> calls_;
};

/// A chart loaded against its declared bindings, with the scripted host (null when it has none).
struct DeclaredChart {
  std::unique_ptr<ScriptedHost> host;  // declared first: outlives the chart, whose functions call it
  std::shared_ptr<const Chart> chart;
};

/// Loads `chart` with the bindings of `bindings_file`, or, when that is empty, of X.bindings.json
/// beside the chart if there is one (else without bindings). `options.bindings` is replaced.
DeclaredChart load_declared_chart(const std::filesystem::path& chart, const std::filesystem::path& bindings_file = {},
                                  LoadOptions options = {});

}  // namespace kestrel::hcsm
