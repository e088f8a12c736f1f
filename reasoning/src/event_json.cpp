// JSON rendering of recognised events; parameter types (car or not) inferred from the patterns.
#include "kestrel/reasoning/event_json.hpp"

#include <cmath>
#include <cstdio>

namespace kestrel::reasoning {

void append_json_string(std::string& out, std::string_view s) {
  out += '"';
  for (char ch : s) {
    auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

namespace {
void append_time(std::string& out, double t) {
  char buf[40];
  if (!std::isfinite(t)) {
    out += "null";
    return;
  }
  std::snprintf(buf, sizeof buf, "%.3f", t);
  out += buf;
}
}  // namespace

EventWriter::EventWriter(const ChronicleSet& set, const SymbolTable& symbols, TracksOf tracks_of)
    : set_(set), sym_(symbols), tracks_of_(std::move(tracks_of)) {
  for (const auto& spec : traffic_primitives()) {
    Symbol s = symbols.find(spec.name);
    if (s == kNoSymbol) continue;
    if (s >= primitive_.size()) primitive_.resize(s + 1, nullptr);
    primitive_[s] = &spec;
  }
  car_params_.resize(set.chronicles.size());
  std::vector<std::vector<bool>> by_name_sym;  // indexed by chronicle name symbol
  for (std::size_t c = 0; c < set.chronicles.size(); ++c) {
    const Chronicle& ch = set.chronicles[c];
    std::vector<bool> var_car(ch.var_names.size(), false);
    for (const auto& p : ch.patterns) {
      const std::vector<bool>* types = nullptr;
      if (p.name < primitive_.size() && primitive_[p.name]) types = &primitive_[p.name]->is_car;
      else if (p.name < by_name_sym.size() && !by_name_sym[p.name].empty()) types = &by_name_sym[p.name];
      if (!types) continue;
      for (int i = 0; i < p.arity && static_cast<std::size_t>(i) < types->size(); ++i)
        if (p.args[static_cast<std::size_t>(i)].is_var && (*types)[static_cast<std::size_t>(i)])
          var_car[p.args[static_cast<std::size_t>(i)].var] = true;
    }
    auto& cp = car_params_[c];
    for (auto v : ch.params) cp.push_back(var_car[v]);
    if (ch.name_symbol >= by_name_sym.size()) by_name_sym.resize(ch.name_symbol + 1);
    auto& named = by_name_sym[ch.name_symbol];
    if (named.empty()) named = cp;
    else
      for (std::size_t i = 0; i < named.size() && i < cp.size(); ++i) named[i] = named[i] || cp[i];
  }
}

bool EventWriter::reportable(const Event& e) const {
  return e.because && !set_.chronicles[static_cast<std::size_t>(e.because->chronicle)].is_private;
}

void EventWriter::value(std::string& out, Symbol v, bool car) const {
  const std::string& text = v < sym_.size() ? sym_.text(v) : std::string();
  if (!car) {
    append_json_string(out, text);
    return;
  }
  out += "{\"car\":";
  append_json_string(out, text);
  out += ",\"tracks\":[";
  bool first = true;
  for (Symbol t : tracks_of_(v)) {
    if (!first) out += ',';
    first = false;
    append_json_string(out, sym_.text(t));
  }
  out += "]}";
}

void EventWriter::write(std::string& out, const Event& e, bool explain) const {
  out += "{\"type\":";
  append_json_string(out, e.name < sym_.size() ? sym_.text(e.name) : std::string("?"));
  if (!e.because) {
    out += ",\"t\":";
    append_time(out, e.t_end);
    const PrimitiveSpec* spec = e.name < primitive_.size() ? primitive_[e.name] : nullptr;
    for (int i = 0; i < e.arity; ++i) {
      out += ',';
      std::string key = spec && static_cast<std::size_t>(i) < spec->args.size() ? spec->args[static_cast<std::size_t>(i)]
                                                                                 : "arg" + std::to_string(i);
      append_json_string(out, key);
      out += ':';
      value(out, e.args[static_cast<std::size_t>(i)], spec && spec->is_car[static_cast<std::size_t>(i)]);
    }
    out += '}';
    return;
  }
  const Explanation& ex = *e.because;
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(ex.chronicle)];
  for (const auto& f : ch.report) {
    out += ',';
    append_json_string(out, f.name);
    out += ':';
    if (f.point >= 0) append_time(out, ex.times[static_cast<std::size_t>(f.point)]);
    else append_json_string(out, f.text);
  }
  const auto& cp = car_params_[static_cast<std::size_t>(ex.chronicle)];
  for (std::size_t i = 0; i < ch.params.size(); ++i) {
    out += ',';
    append_json_string(out, ch.var_names[ch.params[i]]);
    out += ':';
    value(out, e.args[i], cp[i]);
  }
  if (explain) {
    out += ",\"because\":[";
    for (std::size_t i = 0; i < ex.events.size(); ++i) {
      if (i) out += ',';
      write(out, ex.events[i], explain);
    }
    out += ']';
  }
  out += '}';
}

std::string EventWriter::to_json(const Event& e, bool explain) const {
  std::string out;
  out.reserve(256);
  write(out, e, explain);
  return out;
}

}  // namespace kestrel::reasoning
