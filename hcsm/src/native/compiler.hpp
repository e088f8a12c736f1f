// Parser and compiler of the native datamodel's expression language (grammar in docs/HCSM.md).
// Names are resolved here: <data> variables, host signals and functions, builtins, In('state'),
// _event.*, _sessionid, _name. Errors carry the byte offset into the text.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "native/program.hpp"

namespace kestrel::hcsm::detail::native {

struct CompileError : std::runtime_error {
  CompileError(size_t offset_, const std::string& msg) : std::runtime_error(msg), offset(offset_) {}
  size_t offset;
};

class Compiler {
 public:
  /// `state_index` maps a state id to its index or -1.
  Compiler(Module& m, const HostBindings* bindings, std::function<int(std::string_view)> state_index)
      : m_(m), bindings_(bindings), state_index_(std::move(state_index)) {}

  int expression(std::string_view text);  // returns Expr::native index into Module::exprs
  int script(std::string_view text);      // returns index into Module::scripts
  int location(std::string_view text);    // returns the variable slot

 private:
  Module& m_;
  const HostBindings* bindings_;
  std::function<int(std::string_view)> state_index_;
};

}  // namespace kestrel::hcsm::detail::native
