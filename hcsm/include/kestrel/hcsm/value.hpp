// Value: the one data type that crosses the interpreter's boundary — datamodel variables of the native
// ("kestrel") datamodel, event payloads, host-function arguments and results. It holds null, bool,
// int64, double, string, a small fixed vector of up to 4 doubles (positions, velocities), or — for
// payloads converted from ECMAScript/JSON — an immutable shared list or map. Scalars and vectors never
// touch the heap; strings follow std::string (short ones stay inline).
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace kestrel::hcsm {

/// Up to 4 doubles, stored inline (e.g. a NED velocity).
struct SmallVec {
  static constexpr int kCapacity = 4;
  std::array<double, kCapacity> v{};
  uint8_t n = 0;
  bool operator==(const SmallVec& o) const;
};

class Value;
using ValueList = std::vector<Value>;
using ValueMap = std::vector<std::pair<std::string, Value>>;  // keys unique, insertion order kept

class Value {
 public:
  enum class Type : uint8_t { Null, Bool, Int, Double, String, Vector, List, Map };

  Value() = default;
  Value(std::nullptr_t) {}
  Value(bool b) : v_(b) {}
  Value(int i) : v_(static_cast<int64_t>(i)) {}
  Value(int64_t i) : v_(i) {}
  Value(double d) : v_(d) {}
  Value(std::string s) : v_(std::move(s)) {}
  Value(std::string_view s) : v_(std::string(s)) {}
  Value(const char* s) : v_(std::string(s)) {}
  Value(SmallVec v) : v_(v) {}
  Value(ValueList l) : v_(std::make_shared<const ValueList>(std::move(l))) {}
  Value(ValueMap m) : v_(std::make_shared<const ValueMap>(std::move(m))) {}
  /// A vector of 1..4 doubles; more than 4 are dropped.
  static Value vector(std::initializer_list<double> xs);

  Type type() const { return static_cast<Type>(v_.index()); }
  bool is_null() const { return type() == Type::Null; }
  bool is_bool() const { return type() == Type::Bool; }
  bool is_int() const { return type() == Type::Int; }
  bool is_double() const { return type() == Type::Double; }
  bool is_number() const { return is_int() || is_double(); }
  bool is_string() const { return type() == Type::String; }
  bool is_vector() const { return type() == Type::Vector; }
  bool is_list() const { return type() == Type::List; }
  bool is_map() const { return type() == Type::Map; }

  /// Accessors throw std::bad_variant_access on a type mismatch, except as_double (int converts).
  bool as_bool() const { return std::get<bool>(v_); }
  int64_t as_int() const { return std::get<int64_t>(v_); }
  double as_double() const {
    return is_int() ? static_cast<double>(std::get<int64_t>(v_)) : std::get<double>(v_);
  }
  const std::string& as_string() const { return std::get<std::string>(v_); }
  const SmallVec& as_vector() const { return std::get<SmallVec>(v_); }
  const ValueList& as_list() const { return *std::get<std::shared_ptr<const ValueList>>(v_); }
  const ValueMap& as_map() const { return *std::get<std::shared_ptr<const ValueMap>>(v_); }
  /// Map member lookup; nullptr when absent or not a map.
  const Value* find(std::string_view key) const;

  /// ECMAScript-like truthiness: null/false/0/NaN/"" are false, everything else true.
  bool truthy() const;
  /// JSON text (vectors become arrays; non-finite doubles become null). Deterministic.
  std::string to_json() const;
  /// Parses JSON text; throws std::invalid_argument with a message on bad input.
  static Value from_json(std::string_view text);
  /// Human-readable text: strings unquoted, everything else as JSON.
  std::string to_display() const;

  bool operator==(const Value& o) const;
  bool operator!=(const Value& o) const { return !(*this == o); }

 private:
  std::variant<std::monostate, bool, int64_t, double, std::string, SmallVec,
               std::shared_ptr<const ValueList>, std::shared_ptr<const ValueMap>>
      v_;
};

const char* type_name(Value::Type t);

}  // namespace kestrel::hcsm
