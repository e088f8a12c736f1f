// Trace records and sinks. The interpreter emits one MacrostepRecord per macrostep (the initial one
// included) to an optional TraceSink. Records contain only chart ids, event names, values and the
// injected time, so the same chart with the same inputs at the same virtual times gives byte-identical
// JSONL on any machine.
#pragma once

#include <chrono>
#include <cstddef>
#include <deque>
#include <iosfwd>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace kestrel::hcsm {

using Time = std::chrono::microseconds;  // injected time: virtual or steady, never read inside

/// What caused a macrostep.
enum class StepCause : uint8_t {
  Start,     // the initial macrostep
  External,  // an event given to Interpreter::enqueue
  Timer,     // a delayed <send> that fell due
  Send,      // an undelayed <send> to this session, or an event from a parent/child session
  Network,   // an event an I/O processor received (BasicHTTP), or the failure of an asynchronous send
};
const char* to_string(StepCause);

struct TransitionRecord {
  std::string source;
  std::vector<std::string> targets;  // empty for a targetless transition
  std::string event;                 // the descriptor list as written, empty for eventless
};

struct MacrostepRecord {
  Time t{0};
  std::optional<std::string> event;  // external event name; nullopt for the initial macrostep
  std::vector<std::string> exited, entered;  // in exit / entry order, over all microsteps
  std::vector<std::string> configuration;    // active atomic states after the macrostep, sorted
  std::vector<TransitionRecord> transitions;  // in the order taken
  std::vector<std::string> internal_events;   // internal events consumed (raise, done.*, error.*)
  std::vector<std::string> sends;             // "event->target" for every <send> executed
  std::vector<std::string> calls;             // host calls "name(args)" (a ScriptedHost's, see script.hpp)
  std::vector<std::string> logs;              // "label: value" for every <log>
  std::vector<std::string> errors;            // error.* messages raised
  StepCause cause = StepCause::Start;
  std::string session;  // empty for the top session; the invoke id path for child sessions
  bool finished = false;  // the session reached a top-level <final>
};

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void macrostep(const MacrostepRecord&) = 0;
};

/// Renders a record as one line of JSON (no trailing newline):
/// {"t":SECONDS,"event":NAME|null,"exited":[..],"entered":[..],"configuration":[..],"transitions":[..],
///  ...} — keys in fixed order, empty optional arrays omitted, numbers printed exactly.
std::string to_json_line(const MacrostepRecord&);

/// One JSON object per line per macrostep.
class JsonlTraceSink : public TraceSink {
 public:
  explicit JsonlTraceSink(std::ostream& out) : out_(out) {}
  void macrostep(const MacrostepRecord& r) override;

 private:
  std::ostream& out_;
};

/// Keeps the last `capacity` records in memory (thread-safe snapshot()).
class RingTraceSink : public TraceSink {
 public:
  explicit RingTraceSink(size_t capacity) : capacity_(capacity) {}
  void macrostep(const MacrostepRecord& r) override;
  std::vector<MacrostepRecord> snapshot() const;
  size_t total() const;  // records ever received

 private:
  size_t capacity_;
  mutable std::mutex mu_;
  std::deque<MacrostepRecord> records_;
  size_t total_ = 0;
};

}  // namespace kestrel::hcsm
