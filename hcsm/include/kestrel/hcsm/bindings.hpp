// HostBindings: the names a native ("kestrel") datamodel chart may use besides its own <data>:
// C++ functions (callable in expressions and <script>) and typed read-only signals (read live at each
// evaluation, e.g. "state.alt_m"). Names are resolved when the chart is loaded; an unknown name is a
// load error. The chart copies the functions; the signal pointers must outlive every interpreter.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm {

/// A host function. It may throw std::exception to signal a run-time failure: the interpreter turns
/// that into `error.execution`, never an exception out of step().
using HostFunction = std::function<Value(std::span<const Value> args)>;

class HostBindings {
 public:
  using Signal = std::variant<const double*, const bool*, const int64_t*>;

  void function(std::string name, HostFunction fn) { functions_[std::move(name)] = std::move(fn); }
  /// A function that takes exactly `arity` arguments: a call with another count is a load error.
  void function(std::string name, HostFunction fn, int arity) {
    arities_[name] = arity;
    functions_[std::move(name)] = std::move(fn);
  }
  /// The declared arity of `name`, or -1 when it takes any number.
  int arity(std::string_view name) const {
    auto it = arities_.find(name);
    return it == arities_.end() ? -1 : it->second;
  }
  void signal(std::string name, const double* source) { signals_[std::move(name)] = source; }
  void signal(std::string name, const bool* source) { signals_[std::move(name)] = source; }
  void signal(std::string name, const int64_t* source) { signals_[std::move(name)] = source; }

  const std::map<std::string, HostFunction, std::less<>>& functions() const { return functions_; }
  const std::map<std::string, Signal, std::less<>>& signals() const { return signals_; }

 private:
  std::map<std::string, HostFunction, std::less<>> functions_;
  std::map<std::string, Signal, std::less<>> signals_;
  std::map<std::string, int, std::less<>> arities_;
};

}  // namespace kestrel::hcsm
