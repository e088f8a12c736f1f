// Incremental chronicle recognition. Events arrive in time order; the engine keeps partial instances
// (bindings of variables, times of matched events), forks an instance for every event that can extend
// it (complete recognition: every set of events that satisfies a chronicle is found), discards
// instances whose constraints can no longer be met (expiry, non-occurrence violations), and reports each
// recognised instance with the events that made it. A recognition is itself an event, pushed through the
// engine in the same step, so chronicles can use other chronicles. Memory is bounded by the number of
// partial instances alive within the chronicles' time windows (every chronicle is bounded, see
// chronicle.hpp), not by the length of the stream.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <queue>
#include <vector>

#include "kestrel/reasoning/chronicle.hpp"

namespace kestrel::reasoning {

struct Explanation;

/// An event: a primitive observation (t_start == t_end) or a recognised chronicle (with `because`).
struct Event {
  Symbol name = kNoSymbol;
  std::uint8_t arity = 0;
  std::array<Symbol, kMaxArgs> args{};
  double t_start = 0;
  double t_end = 0;
  std::shared_ptr<const Explanation> because;  // null for primitive events
};

/// Why a chronicle instance was recognised: the chronicle (index in the engine's set), the event matched
/// by each of its patterns (in pattern order) and the time of each time point.
struct Explanation {
  int chronicle = -1;
  std::vector<Event> events;
  std::vector<double> times;
};

struct EngineStats {
  std::uint64_t events = 0;          // primitive events pushed
  std::uint64_t late = 0;            // pushed with a time before the engine's current time (ignored)
  std::uint64_t recognised = 0;      // chronicle instances recognised (private ones included)
  std::uint64_t forks = 0;           // partial instances created
  std::uint64_t expired = 0;         // discarded because a time window passed
  std::uint64_t violated = 0;        // discarded by a non-occurrence window
  std::size_t live = 0;              // partial instances alive now
  std::size_t peak_live = 0;
};

class ChronicleEngine {
 public:
  /// The set must be finalized (finalize_chronicles). The engine keeps a reference to it.
  explicit ChronicleEngine(const ChronicleSet& set);
  ~ChronicleEngine();

  /// Pushes one event at time e.t_end (not before the last pushed or advanced time: such an event is
  /// counted as late and ignored). Recognitions completed by it — and by chronicles using those — are
  /// appended to `out` in the order found.
  void push(const Event& e, std::vector<Event>& out);
  /// Lets time pass without an event: expires instances whose windows closed before `now_s`, completes
  /// instances that waited for a non-occurrence window to close.
  void advance(double now_s, std::vector<Event>& out);
  /// End of stream: completes instances whose windows closed by the last time seen.
  void finish(std::vector<Event>& out);

  const EngineStats& stats() const { return stats_; }
  const ChronicleSet& set() const { return set_; }
  double now() const { return now_; }

 private:
  struct Match;
  struct Instance;
  struct Ref {
    std::uint32_t id, gen;
  };
  struct Timed {
    double t;
    std::uint32_t id, gen;
    bool operator>(const Timed& o) const { return t > o.t; }
  };

  void process(const Event& e, std::vector<Event>& out, std::vector<Event>& work);
  bool try_assign(const Instance& from, int chronicle, int pattern, const Event& e, Instance& child) const;
  bool windows_ok(const Instance& inst) const;
  double domain_hi(const Instance& inst, int point) const;
  void forbid(Instance& inst, int window, const Event& e);
  void settle(Instance&& child, std::vector<Event>& out, std::vector<Event>& work);
  void recognise(const Instance& inst, std::vector<Event>& out, std::vector<Event>& work);
  void index_instance(std::uint32_t id);
  void rebuild_index();
  std::uint64_t key(int chronicle, int slot, std::uint8_t mask, const std::array<Symbol, kMaxArgs>& vals) const;
  std::uint8_t bound_mask(const Instance& inst, const Pattern& p) const;
  std::uint32_t allocate();
  void release(std::uint32_t id);

  const ChronicleSet& set_;
  std::vector<std::vector<std::pair<int, int>>> by_name_;  // symbol -> (chronicle, slot)
  std::vector<std::vector<std::vector<std::uint8_t>>> masks_;  // [chronicle][slot] masks in use
  struct Index;  // flat hash of (chronicle, slot, bound values) -> chain of instance refs
  std::unique_ptr<Index> index_;
  std::size_t index_refs_ = 0;
  std::vector<Instance> pool_;
  std::vector<Instance> blanks_;  // one empty instance per chronicle
  std::vector<Instance> children_;
  std::vector<std::uint32_t> kills_;
  std::vector<std::uint32_t> free_;
  std::priority_queue<Timed, std::vector<Timed>, std::greater<>> expiry_, pending_;
  std::vector<std::uint32_t> candidates_;
  double now_;
  EngineStats stats_;
};

}  // namespace kestrel::reasoning
