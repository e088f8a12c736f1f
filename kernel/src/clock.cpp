// The real-time clock: steady_clock relative to the moment the clock was made.
#include "kestrel/kernel/clock.hpp"

#include <thread>

namespace kestrel::kernel {

SteadyClock::SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}

Time SteadyClock::now() const {
  return std::chrono::duration_cast<Time>(std::chrono::steady_clock::now() - epoch_);
}

void SteadyClock::sleep_until(Time t) { std::this_thread::sleep_until(epoch_ + t); }

}  // namespace kestrel::kernel
