// Injected time for the executive. Nothing in Kestrel reads a clock on its own: a loop is handed a
// Clock. `VirtualClock` jumps straight to the requested time (lockstep simulation, tests);
// `SteadyClock` is the real-time one, sleeping until the requested instant.
#pragma once

#include <chrono>

namespace kestrel::kernel {

using Time = std::chrono::microseconds;  ///< time since the run started

inline double to_seconds(Time t) { return std::chrono::duration<double>(t).count(); }
inline Time from_seconds(double s) {
  return std::chrono::duration_cast<Time>(std::chrono::duration<double>(s));
}

class Clock {
 public:
  virtual ~Clock() = default;
  virtual Time now() const = 0;
  /// Returns when now() >= t (at once if it already is).
  virtual void sleep_until(Time t) = 0;
};

class VirtualClock final : public Clock {
 public:
  Time now() const override { return now_; }
  void sleep_until(Time t) override {
    if (t > now_) now_ = t;
  }

 private:
  Time now_{0};
};

class SteadyClock final : public Clock {
 public:
  SteadyClock();
  Time now() const override;
  void sleep_until(Time t) override;

 private:
  std::chrono::steady_clock::time_point epoch_;
};

}  // namespace kestrel::kernel
