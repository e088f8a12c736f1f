// Event scripts in the SCION test-framework layout, and the virtual-time runner shared by
// `kestrel hcsm run|test|bench`, the conformance tests and the benchmarks:
//   {"initialConfiguration":[ids]?, "events":[{"event":{"name":N,"data":D?},"after":MS?,
//     "nextConfiguration":[ids]?}]}
// `after` advances the virtual clock by MS milliseconds (firing what falls due) before the event is sent.
// Kestrel extension for charts with declared host bindings (declared_bindings.hpp): "signals":
// {NAME: VALUE} at the top level (before start) and in an event (just before it is sent) set the
// scripted host's signals.
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/interpreter.hpp"

namespace kestrel::hcsm {

class ScriptedHost;

using SignalValues = std::vector<std::pair<std::string, Value>>;

struct ScriptedEvent {
  Event event;
  Time after{0};
  SignalValues signals;  // set just before the event is sent
  std::optional<std::vector<std::string>> expected;  // nextConfiguration, sorted
};

struct EventScript {
  std::optional<std::vector<std::string>> initial;  // initialConfiguration, sorted
  SignalValues signals;                             // set before start
  std::vector<ScriptedEvent> events;
};

/// Throws LoadError naming file:line:col for bad JSON or a bad layout.
EventScript load_event_script(const std::filesystem::path& file);
EventScript parse_event_script(std::string_view json, const std::string& source_name);

/// One macrostep of the top session as the runner reports it.
struct RunStep {
  int step = 0;
  Time t{0};
  std::optional<std::string> event;
  bool scripted = false;
  std::vector<std::string> configuration;
};

struct RunOptions {
  Time max_time = std::chrono::seconds(60);  // virtual time limit after the script
  TraceSink* trace = nullptr;                // every record, child sessions included
  std::ostream* log = nullptr;
  int microstep_limit = 10000;
  uint64_t instant_microstep_limit = 1'000'000;  // see InterpreterOptions
  HttpEventProcessor* http = nullptr;        // BasicHTTP processor (see InterpreterOptions::http)
  /// The host of a chart loaded with declared bindings: the script's signals go to it (a script that
  /// sets signals without one, or sends an event it does not declare, is a LoadError), and each
  /// macrostep's record gets the calls made during it.
  ScriptedHost* host = nullptr;
};

struct RunResult {
  bool finished = false;
  std::string halted;  // non-empty: the interpreter halted (Interpreter::halted), the run stopped there
  std::optional<std::string> done_state;
  Time t{0};
  int steps = 0;
};

/// Runs the script on a fresh interpreter; `on_step` sees the initial macrostep (step 0), every
/// scripted event after its macrostep, and every macrostep caused by timers or sends.
RunResult run_script(std::shared_ptr<const Chart> chart, const EventScript& script, const RunOptions& options,
                     const std::function<void(const RunStep&)>& on_step = {});

}  // namespace kestrel::hcsm
