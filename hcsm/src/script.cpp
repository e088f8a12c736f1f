// Event-script parsing and the virtual-time runner.
#include "kestrel/hcsm/script.hpp"

#include "kestrel/hcsm/declared_bindings.hpp"

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "json_input.hpp"
#include <sstream>

namespace kestrel::hcsm {
namespace {


std::vector<std::string> ids(const nlohmann::ordered_json& j, const std::string& src, const char* what) {
  if (!j.is_array()) throw LoadError(src, 1, 1, std::string(what) + " must be an array of state ids");
  std::vector<std::string> out;
  for (const auto& x : j) {
    if (!x.is_string()) throw LoadError(src, 1, 1, std::string(what) + " must hold strings");
    out.push_back(x.get<std::string>());
  }
  std::sort(out.begin(), out.end());
  return out;
}

SignalValues signal_values(const nlohmann::ordered_json& j, const std::string& src, const std::string& where) {
  if (!j.is_object()) throw LoadError(src, 1, 1, where + ": \"signals\" must map signal names to values");
  SignalValues out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (!it.value().is_primitive() || it.value().is_null() || it.value().is_string())
      throw LoadError(src, 1, 1, where + ": signal '" + it.key() + "' takes a number or a boolean");
    out.emplace_back(it.key(), Value::from_json(it.value().dump()));
  }
  return out;
}

}  // namespace

EventScript parse_event_script(std::string_view text, const std::string& src) {
  auto j = detail::parse_json_input(text, src);
  if (!j.is_object()) throw LoadError(src, 1, 1, "an event script is a JSON object with an \"events\" array");
  EventScript s;
  if (j.contains("initialConfiguration")) s.initial = ids(j["initialConfiguration"], src, "initialConfiguration");
  if (j.contains("signals")) s.signals = signal_values(j["signals"], src, "script");
  if (!j.contains("events")) return s;
  if (!j["events"].is_array()) throw LoadError(src, 1, 1, "\"events\" must be an array");
  int n = 0;
  for (const auto& e : j["events"]) {
    ++n;
    std::string where = "events[" + std::to_string(n - 1) + "]";
    if (!e.is_object() || !e.contains("event") || !e["event"].is_object() || !e["event"].contains("name") ||
        !e["event"]["name"].is_string())
      throw LoadError(src, 1, 1, where + ": expected {\"event\":{\"name\":\"...\"}}");
    ScriptedEvent se;
    se.event.name = e["event"]["name"].get<std::string>();
    if (e["event"].contains("data")) se.event.data = Value::from_json(e["event"]["data"].dump());
    if (e.contains("after")) {
      if (!e["after"].is_number() || e["after"].get<double>() < 0)
        throw LoadError(src, 1, 1, where + ": \"after\" must be a non-negative number of milliseconds");
      se.after = Time{static_cast<int64_t>(e["after"].get<double>() * 1000.0)};
    }
    if (e.contains("signals")) se.signals = signal_values(e["signals"], src, where);
    if (e.contains("nextConfiguration")) se.expected = ids(e["nextConfiguration"], src, "nextConfiguration");
    s.events.push_back(std::move(se));
  }
  return s;
}

EventScript load_event_script(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw LoadError(file.string(), 0, 0, "cannot read file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return parse_event_script(ss.str(), file.string());
}

namespace {

/// Forwards records (with the host calls made during them) to the user's sink and reports
/// top-session macrosteps to the runner.
class RunnerSink : public TraceSink {
 public:
  RunnerSink(TraceSink* next, const std::function<void(const RunStep&)>& cb, ScriptedHost* host)
      : next_(next), cb_(cb), host_(host) {}
  void macrostep(const MacrostepRecord& r) override {
    if (next_ && host_) {
      MacrostepRecord with = r;
      with.calls = host_->take_calls();
      next_->macrostep(with);
    } else if (next_) {
      next_->macrostep(r);
    }
    if (!r.session.empty()) return;
    RunStep s;
    s.step = steps_++;
    s.t = r.t;
    s.event = r.event;
    s.scripted = r.cause == StepCause::External;
    s.configuration = r.configuration;
    if (s.scripted) seen_external_ = true;
    if (cb_) cb_(s);
  }
  /// Call after each scripted event: reports it if no macrostep took it (the session had finished).
  void scripted_done(const std::string& name, Time t, const std::vector<std::string>& config) {
    if (!seen_external_) {
      RunStep s;
      s.step = steps_++;
      s.t = t;
      s.event = name;
      s.scripted = true;
      s.configuration = config;
      if (cb_) cb_(s);
    }
    seen_external_ = false;
  }
  int steps() const { return steps_; }

 private:
  TraceSink* next_;
  const std::function<void(const RunStep&)>& cb_;
  ScriptedHost* host_;
  bool seen_external_ = false;
  int steps_ = 0;
};

}  // namespace

RunResult run_script(std::shared_ptr<const Chart> chart, const EventScript& script, const RunOptions& o,
                     const std::function<void(const RunStep&)>& on_step) {
  auto set_signals = [&](const SignalValues& values, const std::string& where) {
    if (values.empty()) return;
    if (!o.host) throw LoadError(where, 0, 0, "the script sets signals but the chart has no declared bindings");
    for (const auto& [name, v] : values) {
      try {
        o.host->set_signal(name, v);
      } catch (const std::invalid_argument& e) {
        throw LoadError(o.host->decl().source, 0, 0, where + ": " + e.what());
      }
    }
  };
  if (o.host)
    for (const ScriptedEvent& e : script.events)
      if (!o.host->decl().accepts(e.event.name))
        throw LoadError(o.host->decl().source, 0, 0,
                        "the script sends '" + e.event.name + "', which the host does not declare in \"events\"");
  set_signals(script.signals, "script");
  RunnerSink sink(o.trace, on_step, o.host);
  InterpreterOptions io;
  io.trace = &sink;
  io.log = o.log;
  io.microstep_limit = o.microstep_limit;
  io.instant_microstep_limit = o.instant_microstep_limit;
  io.http = o.http;
  Interpreter it(std::move(chart), io);
  Time now{0};
  it.start(now);
  for (const ScriptedEvent& e : script.events) {
    now += e.after;
    it.step(now);
    set_signals(e.signals, "event '" + e.event.name + "'");
    it.enqueue(e.event);
    it.step(now);
    sink.scripted_done(e.event.name, now, it.configuration());
  }
  Time limit = std::max(now, o.max_time);
  while (!it.finished() && it.halted().empty()) {
    if (it.busy()) {  // a spent macrostep budget left events at this instant
      it.step(now);
      continue;
    }
    auto nt = it.next_timer();
    if (!nt || *nt > limit) break;
    now = std::max(now, *nt);
    it.step(now);
  }
  RunResult r;
  r.finished = it.finished();
  r.halted = it.halted();
  r.done_state = it.done_state();
  r.t = r.finished || !r.halted.empty() ? now : limit;
  r.steps = sink.steps();
  return r;
}

}  // namespace kestrel::hcsm
