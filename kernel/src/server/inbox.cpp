// Per-client bounded inbox (see inbox.hpp).
#include "kestrel/kernel/server/inbox.hpp"

namespace kestrel::kernel::server {

bool Inbox::submit(ClientId client, Command command) {
  std::lock_guard lk(mu_);
  auto& q = queues_[client];
  if (q.size() >= per_client_) return false;
  q.push_back(std::move(command));
  ++size_;
  cv_.notify_one();
  return true;
}

std::deque<std::pair<ClientId, Command>> Inbox::take(std::size_t max) {
  std::lock_guard lk(mu_);
  return take_locked(max);
}

std::deque<std::pair<ClientId, Command>> Inbox::try_take(std::size_t max) {
  std::unique_lock lk(mu_, std::try_to_lock);
  if (!lk.owns_lock()) return {};
  return take_locked(max);
}

std::deque<std::pair<ClientId, Command>> Inbox::take_locked(std::size_t max) {
  std::deque<std::pair<ClientId, Command>> out;
  while (out.size() < max && size_ > 0) {
    auto it = queues_.lower_bound(next_);
    if (it == queues_.end()) it = queues_.begin();
    out.emplace_back(it->first, std::move(it->second.front()));
    it->second.pop_front();
    --size_;
    next_ = it->first + 1;
    if (it->second.empty()) queues_.erase(it);
  }
  return out;
}

void Inbox::wait(std::chrono::milliseconds timeout) {
  std::unique_lock lk(mu_);
  cv_.wait_for(lk, timeout, [this] { return size_ > 0; });
}

std::size_t Inbox::size() const {
  std::lock_guard lk(mu_);
  return size_;
}

}  // namespace kestrel::kernel::server
