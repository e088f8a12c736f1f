// Trace sinks and the deterministic JSON rendering of macrostep records.
#include <ostream>

#include "kestrel/hcsm/trace.hpp"
#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm {

const char* to_string(StepCause c) {
  switch (c) {
    case StepCause::Start: return "start";
    case StepCause::External: return "external";
    case StepCause::Timer: return "timer";
    case StepCause::Send: return "send";
    case StepCause::Network: return "network";
  }
  return "?";
}

namespace {

void str(std::string& out, const std::string& s) { out += Value(s).to_json(); }

void list(std::string& out, const char* key, const std::vector<std::string>& v, bool always) {
  if (v.empty() && !always) return;
  out += ",\"";
  out += key;
  out += "\":[";
  for (size_t i = 0; i < v.size(); ++i) {
    if (i) out += ',';
    str(out, v[i]);
  }
  out += ']';
}

/// Seconds with exactly the digits needed (microsecond resolution, no float formatting).
std::string seconds(Time t) {
  int64_t us = t.count();
  bool neg = us < 0;
  if (neg) us = -us;
  std::string s = (neg ? "-" : "") + std::to_string(us / 1000000);
  int64_t frac = us % 1000000;
  if (frac) {
    std::string f = std::to_string(frac);
    f.insert(0, 6 - f.size(), '0');
    while (!f.empty() && f.back() == '0') f.pop_back();
    s += "." + f;
  }
  return s;
}

}  // namespace

std::string to_json_line(const MacrostepRecord& r) {
  std::string out = "{\"t\":" + seconds(r.t);
  if (!r.session.empty()) {
    out += ",\"session\":";
    str(out, r.session);
  }
  out += ",\"event\":";
  if (r.event) str(out, *r.event);
  else out += "null";
  out += ",\"cause\":\"";
  out += to_string(r.cause);
  out += '"';
  list(out, "exited", r.exited, true);
  list(out, "entered", r.entered, true);
  list(out, "configuration", r.configuration, true);
  if (!r.transitions.empty()) {
    out += ",\"transitions\":[";
    for (size_t i = 0; i < r.transitions.size(); ++i) {
      const auto& t = r.transitions[i];
      if (i) out += ',';
      out += "{\"source\":";
      str(out, t.source);
      out += ",\"targets\":[";
      for (size_t j = 0; j < t.targets.size(); ++j) {
        if (j) out += ',';
        str(out, t.targets[j]);
      }
      out += "]";
      if (!t.event.empty()) {
        out += ",\"event\":";
        str(out, t.event);
      }
      out += '}';
    }
    out += ']';
  }
  list(out, "internal", r.internal_events, false);
  list(out, "sends", r.sends, false);
  list(out, "calls", r.calls, false);
  list(out, "logs", r.logs, false);
  list(out, "errors", r.errors, false);
  if (r.finished) out += ",\"finished\":true";
  out += '}';
  return out;
}

void JsonlTraceSink::macrostep(const MacrostepRecord& r) { out_ << to_json_line(r) << '\n'; }

void RingTraceSink::macrostep(const MacrostepRecord& r) {
  std::lock_guard lock(mu_);
  ++total_;
  if (capacity_ == 0) return;
  if (records_.size() == capacity_) records_.pop_front();
  records_.push_back(r);
}

std::vector<MacrostepRecord> RingTraceSink::snapshot() const {
  std::lock_guard lock(mu_);
  return {records_.begin(), records_.end()};
}

size_t RingTraceSink::total() const {
  std::lock_guard lock(mu_);
  return total_;
}

}  // namespace kestrel::hcsm
