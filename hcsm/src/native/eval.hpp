// Evaluation of compiled native expressions. Throws EvalError on a run-time failure (type mismatch,
// division by zero, host function failure); the interpreter turns it into error.execution.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

#include "event_rec.hpp"
#include "native/program.hpp"

namespace kestrel::hcsm::detail::native {

struct EvalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Env {
  Value* vars = nullptr;
  const EventRec* event = nullptr;
  const uint8_t* active = nullptr;
  const std::string* sessionid = nullptr;
  const std::string* name = nullptr;
};

Value eval(const Module& m, int node, const Env& env);
/// Assigns with the variable's type discipline: a variable keeps the type of its first non-null
/// value; int converts to double; anything else is an EvalError.
void assign(Value& var, Value v, const std::string& var_name);

}  // namespace kestrel::hcsm::detail::native
