// The native ("kestrel") datamodel's compiled form: expression trees over a flat node array, scripts
// as statement lists, and the variable table. Compiled once at load time (compiler.hpp); evaluated
// without heap allocation for scalar and vector values (eval.hpp).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kestrel/hcsm/bindings.hpp"
#include "kestrel/hcsm/value.hpp"

namespace kestrel::hcsm::detail::native {

enum class Op : uint8_t {
  Const, Var, SignalD, SignalB, SignalI, Call, Builtin,
  Neg, Not, Add, Sub, Mul, Div, Mod, Eq, Ne, Lt, Le, Gt, Ge, And, Or, Cond,
  In, EventField, Member, Index, SessionId, ChartName
};

enum class Builtin : uint8_t { Abs, Min, Max, Sqrt, Floor, Ceil, Round, Clamp, Vec, Int, Double, Bool,
                               Str, Len, IsNull };

enum class EventField : uint8_t { Name, Type, SendId, Origin, OriginType, InvokeId, Data };

struct Node {
  Op op = Op::Const;
  uint8_t sub = 0;  // Builtin / EventField
  int a = -1, b = -1, c = -1;
  int first_arg = 0, nargs = 0;
  int index = -1;  // variable slot, function index, state index
  const void* ptr = nullptr;
  Value k;          // constant; member name for Member
};

struct Statement {
  int target_slot = -1;  // -1: expression statement (a call)
  int expr = -1;
};

struct Module {
  std::vector<Node> nodes;
  std::vector<int> args;
  std::vector<int> exprs;                      // Expr::native -> root node
  std::vector<std::vector<Statement>> scripts; // Expr::native -> statements (for <script>)
  std::vector<std::string> var_names;          // slot -> <data> id
  std::vector<HostFunction> functions;
  std::vector<std::string> function_names;
  int find_var(std::string_view name) const {
    for (size_t i = 0; i < var_names.size(); ++i)
      if (var_names[i] == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace kestrel::hcsm::detail::native
