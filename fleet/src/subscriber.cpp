// The subscriber: one Connection that subscribes on every (re)connection, decodes, dedups and calls
// back, all on the connection's thread.
#include "kestrel/fleet/subscriber.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string_view>

#include <mosquitto.h>

#include "connection.hpp"

namespace kestrel::fleet {

bool SeenSet::insert(std::uint64_t seq) {
  if (seq <= floor_) return false;
  if (!seen_.insert(seq).second) return false;
  while (seen_.size() > window_) {
    floor_ = *seen_.begin();
    seen_.erase(seen_.begin());
  }
  return true;
}

struct Subscriber::Impl {
  SubscriberOptions o;
  SubscriberCallbacks cb;
  std::string filter;
  mutable std::mutex mu;
  SubscriberStats st;
  std::map<std::string, SeenSet> seen;  // by fleet/vehicle/session; connection thread only
  std::unique_ptr<detail::Connection> conn;

  void malformed(const PayloadError& e) {
    {
      std::lock_guard lock(mu);
      ++st.malformed;
    }
    if (cb.malformed) try {
        cb.malformed(e);
      } catch (...) {
      }
  }

  void message(const mosquitto_message& msg) {
    {
      std::lock_guard lock(mu);
      ++st.received;
    }
    const std::string_view topic = msg.topic ? std::string_view(msg.topic) : std::string_view{};
    const std::string_view payload(static_cast<const char*>(msg.payload), msg.payload ? msg.payloadlen : 0);
    Message m;
    try {
      m = decode(topic, payload);
    } catch (const PayloadError& e) {
      malformed(e);
      return;
    } catch (const std::exception& e) {  // decode() promises PayloadError; nothing else may escape a callback
      malformed(PayloadError(std::string(topic.substr(0, 200)), std::string("undecodable: ") + e.what()));
      return;
    }
    m.retained = msg.retain;
    if (exactly_once(m.kind)) {
      const std::string key = m.fleet + "/" + m.vehicle + "/" + m.session;
      auto it = seen.find(key);
      if (it == seen.end()) {
        // Bounded: whoever can publish to the broker could otherwise grow this without end.
        if (seen.size() >= std::max<std::size_t>(1, o.max_sessions)) {
          seen.erase(seen.begin());
          std::lock_guard lock(mu);
          ++st.sessions_forgotten;
        }
        it = seen.emplace(key, SeenSet(o.dedup_window)).first;
      }
      if (!it->second.insert(m.seq)) {
        std::lock_guard lock(mu);
        ++st.duplicates;
        return;
      }
    }
    {
      std::lock_guard lock(mu);
      ++st.delivered;
    }
    if (!cb.message) return;
    try {
      cb.message(m);
    } catch (const std::exception& e) {
      malformed(PayloadError(std::string(topic.substr(0, 200)), std::string("the message callback threw: ") + e.what()));
    } catch (...) {
      malformed(PayloadError(std::string(topic.substr(0, 200)), "the message callback threw"));
    }
  }

  void connection(bool up) {
    {
      std::lock_guard lock(mu);
      st.connected = up;
      if (up) ++st.connects;
    }
    if (cb.connection) try {
        cb.connection(up);
      } catch (...) {
      }
  }
};

Subscriber::Subscriber(SubscriberOptions options, SubscriberCallbacks callbacks) : impl_(std::make_unique<Impl>()) {
  auto& d = *impl_;
  d.o = std::move(options);
  d.cb = std::move(callbacks);
  d.filter = fleet_filter(d.o.fleet);
  detail::ConnectionConfig cc;
  cc.broker = d.o.broker;
  cc.clean_session = d.o.client_id.empty();
  if (cc.clean_session) {
    std::random_device rd;
    char id[40];
    std::snprintf(id, sizeof id, "kestrel-sub-%08x%08x", rd(), rd());
    cc.client_id = id;
  } else {
    cc.client_id = d.o.client_id;
  }
  cc.keepalive_s = d.o.keepalive_s;
  cc.reconnect_min_s = d.o.reconnect_min_s;
  cc.reconnect_max_s = d.o.reconnect_max_s;
  detail::ConnectionHooks h;
  h.connected = [&d](mosquitto* m) {
    mosquitto_subscribe(m, nullptr, d.filter.c_str(), 1);  // every kind is published at QoS <= 1
    d.connection(true);
  };
  h.lost = [&d] { d.connection(false); };
  h.message = [&d](const mosquitto_message& msg) { d.message(msg); };
  d.conn = std::make_unique<detail::Connection>(std::move(cc), std::move(h));
  d.conn->start();
}

Subscriber::~Subscriber() { stop(); }

void Subscriber::stop() {
  if (!impl_->conn) return;
  impl_->conn->stop(false);
  impl_->conn->join();
}

SubscriberStats Subscriber::stats() const {
  std::lock_guard lock(impl_->mu);
  return impl_->st;
}

}  // namespace kestrel::fleet
