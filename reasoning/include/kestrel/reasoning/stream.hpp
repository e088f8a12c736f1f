// The stream layer: time-stamped samples, the per-stream policy (nominal sample period, maximum delay,
// bounded reorder buffer) and the statistics every stream reports. A `ReorderBuffer` takes samples in
// arrival order and releases them in time order once they are older than the newest sample by more than
// the policy's maximum delay (the watermark). A sample that arrives behind the watermark is *late*: it
// is counted and handed to the late handler — never silently dropped. Time is the samples' own time
// (seconds in the input's time base); the buffer never reads a clock.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace kestrel::reasoning {

/// A value observed at time t_s (seconds, the input's own time base).
template <class T>
struct Sample {
  double t_s = 0;
  T value{};
};

/// How a stream behaves. All durations in seconds.
struct StreamPolicy {
  /// Nominal period between samples of one source (0: event stream without period). Gaps longer than
  /// `gap_factor` periods are counted in StreamStats::gaps.
  double sample_period_s = 0;
  double gap_factor = 3;
  /// A sample may arrive up to this long after newer samples and still be put in time order.
  double max_delay_s = 0;
  /// At most this many samples wait in the reorder buffer; beyond it the oldest is released early
  /// (counted in `forced`).
  std::size_t reorder_capacity = 1 << 16;
};

/// What happened on a stream. `late` samples arrived behind the watermark; `forced` ones were released
/// before their delay because the buffer was full.
struct StreamStats {
  std::uint64_t in = 0;
  std::uint64_t out = 0;
  std::uint64_t late = 0;
  std::uint64_t forced = 0;
  std::uint64_t gaps = 0;
};

/// Puts samples back in time order within the policy's maximum delay. Ties keep arrival order.
template <class T>
class ReorderBuffer {
 public:
  using Sink = std::function<void(const Sample<T>&)>;

  /// `on_time` receives samples in time order; `on_late` receives late ones (time behind the watermark)
  /// in arrival order — both are required.
  ReorderBuffer(StreamPolicy policy, Sink on_time, Sink on_late)
      : policy_(policy), on_time_(std::move(on_time)), on_late_(std::move(on_late)) {}

  void push(Sample<T> s) {
    ++stats_.in;
    if (s.t_s < released_t_) {
      ++stats_.late;
      on_late_(s);
      return;
    }
    newest_t_ = std::max(newest_t_, s.t_s);
    heap_.push(Entry{std::move(s), seq_++});
    release(newest_t_ - policy_.max_delay_s);
    while (heap_.size() > policy_.reorder_capacity) {
      ++stats_.forced;
      pop_one();
    }
  }

  /// Releases everything still buffered (end of stream).
  void flush() { release(std::numeric_limits<double>::infinity()); }

  /// The time before which no sample is accepted any more.
  double watermark() const { return released_t_; }
  const StreamStats& stats() const { return stats_; }
  std::size_t buffered() const { return heap_.size(); }

 private:
  struct Entry {
    Sample<T> s;
    std::uint64_t seq;
    bool operator<(const Entry& o) const {  // priority_queue is a max-heap: invert
      return s.t_s != o.s.t_s ? s.t_s > o.s.t_s : seq > o.seq;
    }
  };
  void release(double up_to) {
    while (!heap_.empty() && heap_.top().s.t_s <= up_to) pop_one();
  }
  void pop_one() {
    Entry e = heap_.top();
    heap_.pop();
    released_t_ = std::max(released_t_, e.s.t_s);
    ++stats_.out;
    on_time_(e.s);
  }

  StreamPolicy policy_;
  Sink on_time_, on_late_;
  std::priority_queue<Entry> heap_;
  std::uint64_t seq_ = 0;
  double newest_t_ = -std::numeric_limits<double>::infinity();
  double released_t_ = -std::numeric_limits<double>::infinity();
  StreamStats stats_;
};

/// Counts gaps of one periodic source: call `observe` with each sample time of that source.
class GapCounter {
 public:
  explicit GapCounter(const StreamPolicy& p) : limit_s_(p.sample_period_s * p.gap_factor) {}
  /// True when the time since the previous sample exceeds gap_factor periods.
  bool observe(double t_s) {
    bool gap = limit_s_ > 0 && have_ && t_s - last_t_ > limit_s_;
    last_t_ = t_s;
    have_ = true;
    return gap;
  }

 private:
  double limit_s_;
  double last_t_ = 0;
  bool have_ = false;
};

/// A processing unit in a chain: receives samples of In and emits samples of Out to its sink.
/// Units are plain objects wired by their owner (see traffic.hpp); this is the shared shape.
template <class In, class Out>
class Unit {
 public:
  using Sink = std::function<void(const Sample<Out>&)>;
  virtual ~Unit() = default;
  void connect(Sink sink) { sink_ = std::move(sink); }
  virtual void push(const Sample<In>& s) = 0;

 protected:
  void emit(const Sample<Out>& s) const {
    if (sink_) sink_(s);
  }

 private:
  Sink sink_;
};

}  // namespace kestrel::reasoning
