// Declared host bindings (X.bindings.json): the reader, with file:line:col errors, and the scripted
// host that records calls and holds signal values (see declared_bindings.hpp).
#include "kestrel/hcsm/declared_bindings.hpp"

#include <nlohmann/json.hpp>

#include "json_input.hpp"

#include <stdexcept>

#include "file_access.hpp"
#include "kestrel/hcsm/chart.hpp"

namespace kestrel::hcsm {
namespace {

using json = nlohmann::ordered_json;


/// Reports a problem at the first occurrence of the quoted `key` (the JSON reader keeps no
/// positions for values; the key a user wrote is where to look).
[[noreturn]] void fail_at_key(std::string_view text, const std::string& src, const std::string& key,
                              const std::string& what) {
  size_t at = text.find("\"" + key + "\"");
  auto [l, c] = detail::line_col(text, at == std::string_view::npos ? 0 : at);
  throw LoadError(src, l, c, what);
}

bool descriptor_matches(std::string_view d, std::string_view name) {
  if (d == "*" || d == ".*") return true;
  if (d.size() >= 2 && d.substr(d.size() - 2) == ".*") d.remove_suffix(2);
  return name.size() >= d.size() && name.compare(0, d.size(), d) == 0 &&
         (name.size() == d.size() || name[d.size()] == '.');
}

Value signal_value(const json& v, SignalType t, bool* ok) {
  *ok = true;
  switch (t) {
    case SignalType::Double:
      if (v.is_number()) return Value(v.get<double>());
      break;
    case SignalType::Bool:
      if (v.is_boolean()) return Value(v.get<bool>());
      break;
    case SignalType::Int:
      if (v.is_number_integer()) return Value(v.get<int64_t>());
      break;
  }
  *ok = false;
  return {};
}

const char* type_name(SignalType t) {
  switch (t) {
    case SignalType::Double: return "double";
    case SignalType::Bool: return "bool";
    case SignalType::Int: return "int";
  }
  return "?";
}

}  // namespace

bool BindingsDecl::accepts(std::string_view event) const {
  if (events.empty()) return true;
  for (const auto& d : events)
    if (descriptor_matches(d, event)) return true;
  return false;
}

BindingsDecl parse_bindings_decl(std::string_view text, const std::string& src) {
  json j = detail::parse_json_input(text, src);
  if (!j.is_object())
    throw LoadError(src, 1, 1, "a bindings file is a JSON object with \"functions\", \"signals\" and \"events\"");
  BindingsDecl d;
  d.source = src;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    if (k != "host" && k != "functions" && k != "signals" && k != "events" && k != "comment")
      fail_at_key(text, src, k, "unknown key '" + k + "' (expected host, functions, signals, events, comment)");
  }
  if (j.contains("host")) {
    if (!j["host"].is_string()) fail_at_key(text, src, "host", "\"host\" must be a string");
    d.host = j["host"].get<std::string>();
  }
  if (j.contains("functions")) {
    const json& f = j["functions"];
    if (!f.is_object()) fail_at_key(text, src, "functions", "\"functions\" must map names to parameter lists");
    for (auto it = f.begin(); it != f.end(); ++it) {
      FunctionDecl fd;
      const json* params = &it.value();
      if (it.value().is_object()) {
        for (auto k = it.value().begin(); k != it.value().end(); ++k)
          if (k.key() != "params" && k.key() != "returns")
            fail_at_key(text, src, it.key(), "function '" + it.key() + "': unknown key '" + k.key() +
                                                 "' (expected params, returns)");
        if (!it.value().contains("params"))
          fail_at_key(text, src, it.key(), "function '" + it.key() + "' needs \"params\"");
        params = &it.value()["params"];
        if (it.value().contains("returns")) fd.returns = Value::from_json(it.value()["returns"].dump());
      }
      if (!params->is_array())
        fail_at_key(text, src, it.key(), "function '" + it.key() + "': expected a list of parameter names");
      for (const auto& p : *params) {
        if (!p.is_string())
          fail_at_key(text, src, it.key(), "function '" + it.key() + "': parameter names are strings");
        fd.params.push_back(p.get<std::string>());
      }
      d.functions.emplace(it.key(), std::move(fd));
    }
  }
  if (j.contains("signals")) {
    const json& s = j["signals"];
    if (!s.is_object()) fail_at_key(text, src, "signals", "\"signals\" must map names to {\"type\", \"value\"}");
    for (auto it = s.begin(); it != s.end(); ++it) {
      const json& v = it.value();
      if (!v.is_object() || !v.contains("type") || !v["type"].is_string())
        fail_at_key(text, src, it.key(), "signal '" + it.key() + "': expected {\"type\": \"double\"|\"bool\"|\"int\", \"value\": ...}");
      SignalDecl sd;
      std::string t = v["type"].get<std::string>();
      if (t == "double") sd.type = SignalType::Double;
      else if (t == "bool") sd.type = SignalType::Bool;
      else if (t == "int") sd.type = SignalType::Int;
      else fail_at_key(text, src, it.key(), "signal '" + it.key() + "': type '" + t + "' is not double, bool or int");
      for (auto k = v.begin(); k != v.end(); ++k)
        if (k.key() != "type" && k.key() != "value")
          fail_at_key(text, src, it.key(), "signal '" + it.key() + "': unknown key '" + k.key() + "'");
      bool ok = true;
      sd.initial = v.contains("value") ? signal_value(v["value"], sd.type, &ok)
                                       : signal_value(sd.type == SignalType::Bool ? json(false) : json(0), sd.type, &ok);
      if (!ok) fail_at_key(text, src, it.key(), "signal '" + it.key() + "': value is not a " + t);
      d.signals.emplace(it.key(), std::move(sd));
    }
  }
  if (j.contains("events")) {
    const json& e = j["events"];
    if (!e.is_array()) fail_at_key(text, src, "events", "\"events\" must be a list of event descriptors");
    for (const auto& x : e) {
      if (!x.is_string() || x.get<std::string>().empty())
        fail_at_key(text, src, "events", "\"events\" holds non-empty strings");
      d.events.push_back(x.get<std::string>());
    }
  }
  return d;
}

BindingsDecl load_bindings_decl(const std::filesystem::path& file) {
  std::string text;
  try {
    text = detail::read_bounded(file, 4u << 20);
  } catch (const std::runtime_error& e) {
    throw LoadError(file.string(), 0, 0, e.what());
  }
  return parse_bindings_decl(text, file.string());
}

std::filesystem::path bindings_file_for(const std::filesystem::path& chart) {
  std::filesystem::path p = chart;
  p.replace_extension(".bindings.json");
  return p;
}

ScriptedHost::ScriptedHost(BindingsDecl decl) : decl_(std::move(decl)) {
  for (const auto& [name, fd] : decl_.functions) {
    const std::string n = name;
    const Value ret = fd.returns;
    bindings_.function(
        name,
        [this, n, ret](std::span<const Value> args) {
          std::string call = n + "(";
          for (size_t i = 0; i < args.size(); ++i) call += (i ? ", " : "") + args[i].to_json();
          calls_.push_back(call + ")");
          return ret;
        },
        static_cast<int>(fd.params.size()));
  }
  for (const auto& [name, sd] : decl_.signals) {
    switch (sd.type) {
      case SignalType::Double: bindings_.signal(name, &(doubles_[name] = sd.initial.as_double())); break;
      case SignalType::Bool: bindings_.signal(name, &(bools_[name] = sd.initial.as_bool())); break;
      case SignalType::Int: bindings_.signal(name, &(ints_[name] = sd.initial.as_int())); break;
    }
  }
}

ScriptedHost::~ScriptedHost() = default;

void ScriptedHost::set_signal(std::string_view name, const Value& v) {
  auto it = decl_.signals.find(name);
  if (it == decl_.signals.end()) throw std::invalid_argument("no signal '" + std::string(name) + "' is declared");
  const SignalType t = it->second.type;
  auto bad = [&] {
    return std::invalid_argument("signal '" + std::string(name) + "' is a " + type_name(t) + ", not " + v.to_json());
  };
  switch (t) {
    case SignalType::Double:
      if (!v.is_number()) throw bad();
      doubles_.find(name)->second = v.as_double();
      break;
    case SignalType::Bool:
      if (!v.is_bool()) throw bad();
      bools_.find(name)->second = v.as_bool();
      break;
    case SignalType::Int:
      if (!v.is_int()) throw bad();
      ints_.find(name)->second = v.as_int();
      break;
  }
}

std::vector<std::string> ScriptedHost::take_calls() {
  std::vector<std::string> out;
  out.swap(calls_);
  return out;
}

DeclaredChart load_declared_chart(const std::filesystem::path& chart, const std::filesystem::path& bindings_file,
                                  LoadOptions options) {
  DeclaredChart d;
  std::filesystem::path b = bindings_file;
  if (b.empty() && std::filesystem::exists(bindings_file_for(chart))) b = bindings_file_for(chart);
  if (!b.empty()) d.host = std::make_unique<ScriptedHost>(load_bindings_decl(b));
  options.bindings = d.host ? &d.host->bindings() : nullptr;
  d.chart = load_chart(chart, options);
  return d;
}

}  // namespace kestrel::hcsm
