// The viewer's bounded queue (outbox.hpp).
#include "outbox.hpp"

#include <algorithm>

namespace kestrel::station {

bool Outbox::push(Text m, bool telemetry) {
  std::lock_guard lock(m_);
  if (telemetry && telemetry_ >= max_telemetry_) {
    auto oldest = std::find_if(q_.begin(), q_.end(), [](const Item& i) { return i.telemetry; });
    if (oldest != q_.end()) {
      q_.erase(oldest);
      --telemetry_;
      ++dropped_;
    }
  }
  q_.push_back({std::move(m), telemetry});
  telemetry_ += telemetry;
  return q_.size() <= max_total_;
}

Text Outbox::pop() {
  std::lock_guard lock(m_);
  if (q_.empty()) return nullptr;
  Item i = std::move(q_.front());
  q_.pop_front();
  telemetry_ -= i.telemetry;
  return std::move(i.text);
}

std::size_t Outbox::size() const {
  std::lock_guard lock(m_);
  return q_.size();
}

std::size_t Outbox::dropped() const {
  std::lock_guard lock(m_);
  return dropped_;
}

}  // namespace kestrel::station
