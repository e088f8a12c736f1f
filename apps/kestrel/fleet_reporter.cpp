// FleetReporter: flight records as fleet-bus messages (fleet_reporter.hpp).
#include "fleet_reporter.hpp"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "kestrel/fleet/topics.hpp"
#include "kestrel/fleet/track.hpp"

namespace kestrel::cli {

using nlohmann::ordered_json;

namespace {

std::string dump(const ordered_json& j) { return j.dump(-1, ' ', false, ordered_json::error_handler_t::replace); }

std::string telemetry_json(const tasks::TelemetrySample& s) {
  ordered_json j;
  j["lat"] = s.position.lat_deg;
  j["lon"] = s.position.lon_deg;
  j["alt_m"] = s.position.alt_m;
  j["vel_ned_mps"] = {s.vel_ned_mps.x(), s.vel_ned_mps.y(), s.vel_ned_mps.z()};
  j["yaw_deg"] = s.yaw_deg;
  j["mode"] = s.mode;
  j["on_ground"] = s.on_ground;
  return dump(j);
}

/// An event's own JSON as the data object (an object, or {"value": ...} around anything else).
std::string as_object(const std::string& json) {
  auto j = ordered_json::parse(json, nullptr, false);
  if (j.is_discarded()) return dump(ordered_json{{"text", json}});
  if (!j.is_object()) return dump(ordered_json{{"value", j}});
  return dump(j);
}

}  // namespace

const std::vector<std::string>& fleet_options() {
  static const std::vector<std::string> o{"mqtt", "fleet", "name"};
  return o;
}

struct FleetReporter::Tee final : hcsm::TraceSink {
  Tee(fleet::Publisher& p, hcsm::TraceSink* n) : pub(p), next(n) {}
  void macrostep(const hcsm::MacrostepRecord& r) override {
    if (!r.entered.empty() || !r.exited.empty()) {
      ordered_json j;
      j["event"] = r.event ? ordered_json(*r.event) : ordered_json(nullptr);
      j["exited"] = r.exited;
      j["entered"] = r.entered;
      j["configuration"] = r.configuration;
      if (!r.session.empty()) j["session"] = r.session;
      if (r.finished) j["finished"] = true;
      pub.publish(fleet::Kind::transition, std::chrono::duration<double>(r.t).count(), dump(j));
    }
    if (next) next->macrostep(r);
  }
  fleet::Publisher& pub;
  hcsm::TraceSink* next;
};

namespace {
fleet::PublisherOptions options_of(const fleet::BrokerAddress& broker, const std::string& fleet, const std::string& vehicle) {
  fleet::PublisherOptions o;
  o.broker = broker;
  o.fleet = fleet;
  o.vehicle = vehicle;
  return o;
}
}  // namespace

FleetReporter::FleetReporter(const fleet::BrokerAddress& broker, const std::string& fleet, const std::string& vehicle)
    : vehicle_(vehicle), pub_(options_of(broker, fleet, vehicle)) {}

FleetReporter::~FleetReporter() { finish(); }

void FleetReporter::telemetry(const tasks::TelemetrySample& s) {
  std::string data = telemetry_json(s);
  if (s.t_s >= last_state_t_s_ + 1.0) {
    pub_.publish(fleet::Kind::state, s.t_s, data);
    last_state_t_s_ = s.t_s;
  }
  pub_.publish(fleet::Kind::telemetry, s.t_s, std::move(data));
  last_ = s;
}

hcsm::TraceSink* FleetReporter::trace(hcsm::TraceSink* next) {
  tee_ = std::make_unique<Tee>(pub_, next);
  return tee_.get();
}

void FleetReporter::saliency(double t_s, const std::string& json) { pub_.publish(fleet::Kind::saliency, t_s, as_object(json)); }

void FleetReporter::event(double t_s, const std::string& json) { pub_.publish(fleet::Kind::event, t_s, as_object(json)); }

void FleetReporter::track(const fleet::TrackFix& fix) { pub_.publish(fleet::Kind::track, fix.t_s, fleet::track_data(fix)); }

void FleetReporter::finish() {
  if (finished_) return;
  finished_ = true;
  if (last_) pub_.publish(fleet::Kind::state, last_->t_s, telemetry_json(*last_));
  pub_.close();
  const auto st = pub_.stats();
  ordered_json j;
  j["vehicle"] = vehicle_;
  j["session"] = pub_.session();
  j["published"] = st.published;
  j["sent"] = st.sent;
  j["dropped"] = st.dropped;
  j["refused"] = st.refused;
  j["resent"] = st.resent;
  j["unsent"] = st.queued;
  j["connects"] = st.connects;
  j["connect_failures"] = st.connect_failures;
  j["first_seq"] = st.first_seq;
  std::fprintf(stderr, "kestrel fleet: %s\n", dump(j).c_str());
}

double event_time_s(const std::string& json) {
  const auto j = ordered_json::parse(json, nullptr, false);
  if (!j.is_object()) return 0;
  for (const char* k : {"t", "end"})
    if (const auto it = j.find(k); it != j.end() && it->is_number()) return it->get<double>();
  return 0;
}

std::vector<std::unique_ptr<FleetReporter>> fleet_reporters(const Args& args, const std::vector<std::string>& vehicles) {
  std::vector<std::unique_ptr<FleetReporter>> out;
  const auto mqtt = args.get("mqtt");
  if (!mqtt) {
    for (const char* o : {"fleet", "name"})
      if (args.get(o)) throw UsageError(std::string("--") + o + " goes with --mqtt HOST:PORT");
    return out;
  }
  const fleet::BrokerAddress broker = fleet::parse_broker(*mqtt, "--mqtt");
  const std::string fleet = args.get_or("fleet", "default");
  if (!fleet::valid_name(fleet)) throw UsageError("--fleet expects 1-64 of [A-Za-z0-9_.-], got '" + fleet + "'");
  for (const auto& v : vehicles) {
    if (!fleet::valid_name(v)) throw UsageError("--name expects 1-64 of [A-Za-z0-9_.-], got '" + v + "'");
    out.push_back(std::make_unique<FleetReporter>(broker, fleet, v));
  }
  return out;
}

}  // namespace kestrel::cli
