// Value: comparison, truthiness, JSON text in and out.
#include "kestrel/hcsm/value.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace kestrel::hcsm {

bool SmallVec::operator==(const SmallVec& o) const {
  if (n != o.n) return false;
  for (int i = 0; i < n; ++i)
    if (v[static_cast<size_t>(i)] != o.v[static_cast<size_t>(i)]) return false;
  return true;
}

Value Value::vector(std::initializer_list<double> xs) {
  SmallVec v;
  for (double x : xs) {
    if (v.n >= SmallVec::kCapacity) break;
    v.v[v.n++] = x;
  }
  return Value(v);
}

const Value* Value::find(std::string_view key) const {
  if (!is_map()) return nullptr;
  for (const auto& [k, v] : as_map())
    if (k == key) return &v;
  return nullptr;
}

bool Value::truthy() const {
  switch (type()) {
    case Type::Null: return false;
    case Type::Bool: return as_bool();
    case Type::Int: return as_int() != 0;
    case Type::Double: return as_double() != 0 && !std::isnan(as_double());
    case Type::String: return !as_string().empty();
    default: return true;
  }
}

bool Value::operator==(const Value& o) const {
  if (type() != o.type()) return false;
  switch (type()) {
    case Type::List: return as_list() == o.as_list();
    case Type::Map: return as_map() == o.as_map();
    default: return v_ == o.v_;
  }
}

namespace {

void put_double(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";
    return;
  }
  if (d == std::floor(d) && std::fabs(d) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", d);
    out += buf;
    return;
  }
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, d);
  out.append(buf, r.ptr);
}

void put_string(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

void put(std::string& out, const Value& v) {
  switch (v.type()) {
    case Value::Type::Null: out += "null"; break;
    case Value::Type::Bool: out += v.as_bool() ? "true" : "false"; break;
    case Value::Type::Int: out += std::to_string(v.as_int()); break;
    case Value::Type::Double: put_double(out, v.as_double()); break;
    case Value::Type::String: put_string(out, v.as_string()); break;
    case Value::Type::Vector: {
      out += '[';
      const SmallVec& x = v.as_vector();
      for (int i = 0; i < x.n; ++i) {
        if (i) out += ',';
        put_double(out, x.v[static_cast<size_t>(i)]);
      }
      out += ']';
      break;
    }
    case Value::Type::List: {
      out += '[';
      bool first = true;
      for (const auto& e : v.as_list()) {
        if (!first) out += ',';
        first = false;
        put(out, e);
      }
      out += ']';
      break;
    }
    case Value::Type::Map: {
      out += '{';
      bool first = true;
      for (const auto& [k, e] : v.as_map()) {
        if (!first) out += ',';
        first = false;
        put_string(out, k);
        out += ':';
        put(out, e);
      }
      out += '}';
      break;
    }
  }
}

template <class J>
Value from_nl(const J& j, int depth = 0) {
  if (depth > 256) throw std::invalid_argument("JSON nested deeper than 256 levels");
  switch (j.type()) {
    case nlohmann::json::value_t::null: return Value();
    case nlohmann::json::value_t::boolean: return Value(j.template get<bool>());
    case nlohmann::json::value_t::number_integer: return Value(j.template get<int64_t>());
    case nlohmann::json::value_t::number_unsigned: return Value(static_cast<int64_t>(j.template get<uint64_t>()));
    case nlohmann::json::value_t::number_float: return Value(j.template get<double>());
    case nlohmann::json::value_t::string: return Value(j.template get<std::string>());
    case nlohmann::json::value_t::array: {
      ValueList l;
      for (const auto& e : j) l.push_back(from_nl(e, depth + 1));
      return Value(std::move(l));
    }
    case nlohmann::json::value_t::object: {
      ValueMap m;
      for (auto it = j.begin(); it != j.end(); ++it) m.emplace_back(it.key(), from_nl(it.value(), depth + 1));
      return Value(std::move(m));
    }
    default: return Value();
  }
}

}  // namespace

std::string Value::to_json() const {
  std::string out;
  put(out, *this);
  return out;
}

std::string Value::to_display() const { return is_string() ? as_string() : to_json(); }

Value Value::from_json(std::string_view text) {
  try {
    // ordered_json keeps object key order as written.
    return from_nl(nlohmann::ordered_json::parse(text.begin(), text.end()));
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(e.what());
  }
}

const char* type_name(Value::Type t) {
  switch (t) {
    case Value::Type::Null: return "null";
    case Value::Type::Bool: return "bool";
    case Value::Type::Int: return "int";
    case Value::Type::Double: return "double";
    case Value::Type::String: return "string";
    case Value::Type::Vector: return "vector";
    case Value::Type::List: return "list";
    case Value::Type::Map: return "map";
  }
  return "?";
}

}  // namespace kestrel::hcsm
