// The publisher: a bounded queue in front of one Connection (connection.hpp). The caller's thread only
// takes the mutex to push; encoding, sending, acknowledgements and resends happen on the connection's
// thread. Unacknowledged QoS >= 1 messages are kept by message id and go back to the front of the queue
// when the connection is lost, so the next connection sends them again (the subscriber dedups).
#include "kestrel/fleet/publisher.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <stdexcept>

#include <mosquitto.h>
#include <nlohmann/json.hpp>

#include "connection.hpp"
#include "kestrel/fleet/message.hpp"

namespace kestrel::fleet {

namespace {

struct Entry {
  Kind kind;
  std::uint64_t seq;
  double t_s;
  std::string data;
  bool resend = false;
};

std::string random_session() {
  std::random_device rd;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%08x%08x", rd(), rd());
  return buf;
}

std::string status_data(bool online) { return online ? R"({"online":true})" : R"({"online":false})"; }

}  // namespace

struct Publisher::Impl {
  PublisherOptions o;
  std::string topics[std::size(kAllKinds)];
  mutable std::mutex mu;
  std::condition_variable drained_cv;
  std::deque<Entry> queue;
  std::map<int, Entry> inflight;  // network thread only
  std::set<int> early;            // acknowledged (QoS 0 written) before mosquitto_publish returned
  std::uint64_t next_seq = 1;
  double last_t_s = 0;
  bool closed = false;
  bool ended = false;  // the connection thread has finished
  PublisherStats st;
  std::unique_ptr<detail::Connection> conn;

  std::string payload(const Entry& e) const {
    Message m;
    m.kind = e.kind;
    m.fleet = o.fleet;
    m.vehicle = o.vehicle;
    m.session = o.session;
    m.seq = e.seq;
    m.t_s = e.t_s;
    m.data = e.data;
    return encode(m);
  }

  /// Queues a message; the caller holds `mu`. Returns false when it was refused or dropped.
  bool push(Entry e) {
    if (queue.size() >= o.queue_capacity) {
      if (qos_of(e.kind) == 0) {
        ++st.dropped;
        return false;
      }
      const auto oldest = std::find_if(queue.begin(), queue.end(), [](const Entry& q) { return qos_of(q.kind) == 0; });
      if (oldest == queue.end()) {
        ++st.refused;
        return false;
      }
      queue.erase(oldest);
      ++st.dropped;
    }
    queue.push_back(std::move(e));
    return true;
  }

  void pump(mosquitto* m) {
    while (static_cast<int>(inflight.size()) < o.max_inflight) {
      Entry e;
      {
        std::lock_guard lock(mu);
        if (queue.empty()) return;
        e = std::move(queue.front());
        queue.pop_front();
        if (st.first_seq.back() == 0) st.first_seq.back() = e.seq;
      }
      std::string body;
      try {
        body = payload(e);
      } catch (const std::exception&) {  // data that is not a JSON object: never sendable
        std::lock_guard lock(mu);
        ++st.refused;
        continue;
      }
      const int qos = qos_of(e.kind);
      int mid = 0;
      const auto& topic = topics[static_cast<std::size_t>(e.kind)];
      const int rc = mosquitto_publish(m, &mid, topic.c_str(), static_cast<int>(body.size()), body.data(), qos,
                                       retained(e.kind));
      if (rc != MOSQ_ERR_SUCCESS) {  // the connection went away under us: keep it for the next one
        std::lock_guard lock(mu);
        queue.push_front(std::move(e));
        return;
      }
      std::lock_guard lock(mu);
      if (e.resend) ++st.resent;
      if (early.erase(mid)) ++st.sent;
      else inflight.emplace(mid, std::move(e));
    }
  }

  void published(int mid) {
    const auto it = inflight.find(mid);
    if (it == inflight.end()) {  // a QoS 0 message written inside mosquitto_publish
      early.insert(mid);
      return;
    }
    inflight.erase(it);
    std::lock_guard lock(mu);
    ++st.sent;
  }

  void lost() {
    std::vector<Entry> back;
    std::uint64_t gone = 0;  // QoS 0 messages the dead connection had not written
    for (auto& [mid, e] : inflight) {
      if (qos_of(e.kind) > 0) back.push_back(std::move(e));
      else ++gone;
    }
    inflight.clear();
    early.clear();
    std::sort(back.begin(), back.end(), [](const Entry& a, const Entry& b) { return a.seq < b.seq; });
    std::lock_guard lock(mu);
    st.connected = false;
    st.dropped += gone;
    for (auto it = back.rbegin(); it != back.rend(); ++it) {
      it->resend = true;
      queue.push_front(std::move(*it));
    }
  }

  void connected(mosquitto*) {
    std::lock_guard lock(mu);
    st.connected = true;
    ++st.connects;
    st.first_seq.push_back(0);
    // Status online first on every connection (it replaces the retained last will).
    queue.push_front(Entry{Kind::status, next_seq++, last_t_s, status_data(true)});
    ++st.published;
  }

  bool drained() {
    std::lock_guard lock(mu);
    return queue.empty() && inflight.empty();
  }

  void closing(mosquitto* m) {
    Entry e;
    {
      std::lock_guard lock(mu);
      e = Entry{Kind::status, next_seq++, last_t_s, status_data(false)};
      ++st.published;
    }
    const std::string body = payload(e);
    const auto& topic = topics[static_cast<std::size_t>(Kind::status)];
    if (mosquitto_publish(m, nullptr, topic.c_str(), static_cast<int>(body.size()), body.data(), 1, true) ==
        MOSQ_ERR_SUCCESS) {
      std::lock_guard lock(mu);
      ++st.sent;
    }
  }
};

Publisher::Publisher(PublisherOptions options) : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.o = std::move(options);
  if (d.o.session.empty()) d.o.session = random_session();
  if (!valid_name(d.o.session)) throw std::invalid_argument("fleet session '" + d.o.session + "': expected 1-64 of [A-Za-z0-9_.-]");
  if (d.o.queue_capacity < 1 || d.o.max_inflight < 1) throw std::invalid_argument("fleet publisher: queue and in-flight limits must be >= 1");
  for (Kind k : kAllKinds) d.topics[static_cast<std::size_t>(k)] = topic_string({d.o.fleet, d.o.vehicle, k});
  detail::ConnectionConfig cc;
  cc.broker = d.o.broker;
  cc.client_id = "kestrel-" + d.o.fleet + "-" + d.o.vehicle + "-" + d.o.session;
  cc.client_id.resize(std::min<std::size_t>(cc.client_id.size(), 200));
  cc.keepalive_s = d.o.keepalive_s;
  cc.reconnect_min_s = d.o.reconnect_min_s;
  cc.reconnect_max_s = d.o.reconnect_max_s;
  cc.max_inflight = d.o.max_inflight;
  // The last will, sent by the broker if this publisher vanishes: status offline, retained. It is
  // written before any message, so it carries the largest seq there is (status is not deduplicated).
  Message will;
  will.kind = Kind::status;
  will.fleet = d.o.fleet;
  will.vehicle = d.o.vehicle;
  will.session = d.o.session;
  will.seq = UINT64_MAX;
  will.data = R"({"online":false,"will":true})";
  cc.will = detail::Will{d.topics[static_cast<std::size_t>(Kind::status)], encode(will), 1, true};
  detail::ConnectionHooks h;
  h.connected = [&d](mosquitto* m) { d.connected(m); };
  h.lost = [&d] { d.lost(); };
  h.published = [&d](int mid) { d.published(mid); };
  h.pump = [&d](mosquitto* m) { d.pump(m); };
  h.drained = [&d] { return d.drained(); };
  h.closing = [&d](mosquitto* m) { d.closing(m); };
  h.ended = [&d] {
    std::lock_guard lock(d.mu);
    d.ended = true;
    d.st.connected = false;
    d.drained_cv.notify_all();
  };
  h.failed = [&d] {
    std::lock_guard lock(d.mu);
    ++d.st.connect_failures;
  };
  d.conn = std::make_unique<detail::Connection>(std::move(cc), std::move(h));
  d.conn->start();
}

Publisher::~Publisher() { close(); }

bool Publisher::publish(Kind kind, double t_s, std::string data_json) {
  auto& d = *impl_;
  bool ok, was_empty;
  {
    std::lock_guard lock(d.mu);
    if (d.closed) return false;
    d.last_t_s = t_s;
    was_empty = d.queue.empty();
    ok = d.push(Entry{kind, d.next_seq++, t_s, std::move(data_json)});
    if (ok) ++d.st.published;
  }
  // One wake-up per batch: a queue that was not empty has a wake-up pending or a pump under way.
  if (was_empty) d.conn->wake();
  return ok;
}

void Publisher::close() {
  auto& d = *impl_;
  {
    std::unique_lock lock(d.mu);
    if (d.closed) return;
    d.closed = true;
  }
  d.conn->stop(true);
  {
    std::unique_lock lock(d.mu);
    d.drained_cv.wait_for(lock, std::chrono::duration<double>(d.o.close_timeout_s),
                          [&] { return d.ended; });
  }
  d.conn->stop(false);
  d.conn->join();
}

PublisherStats Publisher::stats() const {
  std::lock_guard lock(impl_->mu);
  PublisherStats s = impl_->st;
  s.queued = impl_->queue.size();
  return s;
}

const std::string& Publisher::session() const { return impl_->o.session; }

}  // namespace kestrel::fleet
