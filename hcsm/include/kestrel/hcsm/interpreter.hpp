// Interpreter: runs one session of a Chart with the W3C SCXML algorithm (spec Appendix D). Time is
// injected: start(now) and step(now) are the only places time enters. One thread steps an interpreter;
// enqueue() may be called from any thread. Nothing throws out of step(): run-time failures become
// error.execution / error.communication events and trace records.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm {

struct Event {
  std::string name;
  Value data;
};

class HttpEventProcessor;

struct InterpreterOptions {
  TraceSink* trace = nullptr;  // not owned; must outlive the interpreter
  /// Microsteps allowed in one macrostep; beyond it the macrostep is cut short, the internal queue
  /// dropped, error.execution raised and a trace record written (livelock guard).
  int microstep_limit = 10000;
  /// Macrosteps one step() call may run; beyond it the remaining events stay queued for the next
  /// call (guards against charts that keep sending themselves events through the external queue).
  int macrostep_limit = 100000;
  /// Microsteps (of all sessions) allowed at one virtual instant, across step() calls: a chart that
  /// keeps itself busy without letting time advance (an eventless cycle cut by the microstep limit
  /// that re-sends itself an event, events sent to itself for ever) halts the interpreter beyond
  /// it: halted() says where, and step() does nothing more. Delayed sends pending in the tree and
  /// events queued per session are bounded too (100,000: a send beyond is error.execution /
  /// error.communication).
  uint64_t instant_microstep_limit = 1'000'000;
  /// ECMAScript datamodel: loop iterations plus function calls one evaluation (an expression, a
  /// <script>, an <assign>) may run; beyond it the evaluation is stopped and error.execution raised
  /// (a counted budget, not a time limit: deterministic). Heap allocations and Duktape's native
  /// recursions (calls, compiler recursion, every backtracking step of a regular expression) count
  /// too, one each, so a built-in that works long (a backtracking regular expression) is stopped as
  /// well. 0 means no limit.
  uint64_t script_budget = 1'000'000;
  /// ECMAScript datamodel: bytes one session's heap may hold; an allocation beyond it fails inside
  /// the evaluation, which becomes error.execution ("heap limit ... reached"). 0 means no limit.
  uint64_t script_memory_bytes = 64u << 20;
  /// Sessions nested by <invoke> (the top session is depth 0): an invoke deeper than this is
  /// error.execution instead of a new session (a chart that invokes itself ends here).
  int max_invoke_depth = 16;
  /// Where <log> output goes when there is no trace sink; null discards it.
  std::ostream* log = nullptr;
  /// Basic HTTP Event I/O Processor (kestrel/hcsm/http.hpp): gives every session an access URI in
  /// _ioprocessors and enables <send type="...#BasicHTTPEventProcessor">. Not owned; must outlive the
  /// interpreter. Null: such sends are error.execution (unsupported type).
  HttpEventProcessor* http = nullptr;
};

namespace detail {
class Root;
}

class Interpreter {
 public:
  explicit Interpreter(std::shared_ptr<const Chart> chart, InterpreterOptions options = {});
  ~Interpreter();
  Interpreter(const Interpreter&) = delete;
  Interpreter& operator=(const Interpreter&) = delete;

  /// Initialises the datamodel and runs the initial macrostep at time `now`.
  void start(Time now);
  /// Queues an external event; safe from any thread. Processed by the next step().
  void enqueue(Event e);
  /// Fires timers and delayed sends due at or before `now` (each at its own due time, in order), then
  /// processes the queued external events, until nothing is left to do at `now`.
  void step(Time now);

  bool finished() const;                            // a top-level <final> was reached
  std::optional<std::string> done_state() const;    // its id
  std::vector<std::string> configuration() const;  // active atomic states, sorted
  bool is_active(std::string_view state_id) const;
  std::optional<Time> next_timer() const;           // earliest pending delayed send (any session)
  /// Empty while running; once the instant's work budget (instant_microstep_limit) is spent, why the
  /// interpreter halted (the limit, the time, the session, its states and the event).
  const std::string& halted() const;
  /// Events are queued that a step() at the same time would process (left by a spent budget).
  bool busy() const;
  /// Current value of a datamodel variable (native datamodel: <data> id; ecmascript: global name).
  std::optional<Value> variable(std::string_view name) const;
  const Chart& chart() const;

 private:
  std::unique_ptr<detail::Root> root_;
};

}  // namespace kestrel::hcsm
