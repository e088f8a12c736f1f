// Link: heartbeats, loss detection and message delivery over a transport (see link.hpp).
#include "kestrel/kernel/link/link.hpp"

#include <deque>

namespace kestrel::kernel::link {

const char* to_string(LinkState s) {
  switch (s) {
    case LinkState::kWaiting: return "waiting";
    case LinkState::kUp: return "up";
    case LinkState::kLost: return "lost";
  }
  return "?";
}

Link::Link(std::string name, std::unique_ptr<Transport> transport, LinkOptions options)
    : name_(std::move(name)), transport_(std::move(transport)), opt_(options) {}

void Link::send(Message m) {
  std::vector<uint8_t> bytes;
  encode(Frame{++seq_, std::move(m)}, bytes);
  ++stats_.frames_sent;
  transport_->send(std::move(bytes));
}

void Link::send_event(std::string name, std::string data_json) {
  send(EventMsg{std::move(name), std::move(data_json)});
}

void Link::send_sample(std::string name, double t_s, std::vector<double> values) {
  send(SampleMsg{std::move(name), t_s, std::move(values)});
}

void Link::poll(Time now, LinkHandler& h) {
  now_ = now;
  rx_.clear();
  frames_.clear();
  transport_->receive(rx_);
  if (!rx_.empty()) decoder_.feed(rx_, frames_);
  stats_.decoder = decoder_.stats();
  if (!frames_.empty()) {
    last_rx_ = now;
    if (state_ != LinkState::kUp) {
      state_ = LinkState::kUp;
      h.on_state(state_);
    }
  }
  for (auto& f : frames_) {
    ++stats_.frames_received;
    last_seq_rx_ = f.seq;
    if (std::holds_alternative<Heartbeat>(f.msg)) ++stats_.heartbeats_received;
    else if (auto* e = std::get_if<EventMsg>(&f.msg)) h.on_event(*e);
    else h.on_sample(std::get<SampleMsg>(f.msg));
  }
  const Time period = from_seconds(opt_.heartbeat_period_s);
  if (state_ == LinkState::kUp) {
    bool silent = last_rx_ && now - *last_rx_ > from_seconds(opt_.heartbeat_period_s * opt_.lost_after_periods);
    if (silent || !transport_->connected()) {
      state_ = LinkState::kLost;
      ++stats_.losses;
      h.on_state(state_);
    }
  }
  if (!next_heartbeat_ || now >= *next_heartbeat_) {
    send(Heartbeat{to_seconds(now), last_seq_rx_});
    next_heartbeat_ = (next_heartbeat_ ? *next_heartbeat_ : now) + period;
    if (*next_heartbeat_ <= now) next_heartbeat_ = now + period;
  }
}

namespace {

struct Pipe {
  std::mutex mu;
  std::vector<uint8_t> bytes;
  bool cut = false;
};

class LocalTransport final : public Transport {
 public:
  LocalTransport(std::shared_ptr<Pipe> out, std::shared_ptr<Pipe> in) : out_(std::move(out)), in_(std::move(in)) {}
  void send(std::vector<uint8_t> b) override {
    std::lock_guard lk(out_->mu);
    if (out_->cut || out_->bytes.size() > (4u << 20)) return;
    out_->bytes.insert(out_->bytes.end(), b.begin(), b.end());
  }
  void receive(std::vector<uint8_t>& into) override {
    std::lock_guard lk(in_->mu);
    into.insert(into.end(), in_->bytes.begin(), in_->bytes.end());
    in_->bytes.clear();
  }
  bool connected() const override {
    std::lock_guard lk(in_->mu);
    return !in_->cut;
  }

 private:
  std::shared_ptr<Pipe> out_, in_;
};

}  // namespace

LocalPair make_local_pair() {
  auto ab = std::make_shared<Pipe>(), ba = std::make_shared<Pipe>();
  LocalPair p;
  p.a = std::make_unique<LocalTransport>(ab, ba);
  p.b = std::make_unique<LocalTransport>(ba, ab);
  p.set_cut = [ab, ba](bool cut) {
    for (auto* pipe : {ab.get(), ba.get()}) {
      std::lock_guard lk(pipe->mu);
      pipe->cut = cut;
      if (cut) pipe->bytes.clear();
    }
  };
  return p;
}

}  // namespace kestrel::kernel::link
