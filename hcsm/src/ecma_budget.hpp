// An operation budget for ECMAScript. Duktape is compiled with Debian's configuration, which has
// DUK_USE_EXEC_TIMEOUT_CHECK and DUK_USE_INTERRUPT_COUNTER off and no debugger support, so nothing
// stops a running script from outside. Instead the source is rewritten before it is compiled so
// that every loop iteration and every function call first calls a native tick function; it counts
// down a per-evaluation budget and, once it is spent, throws on every call — so no loop condition can
// pass and no function can be entered again, and the evaluation unwinds as a RangeError the
// interpreter reports as error.execution. Native built-ins are metered from inside Duktape: every
// allocation (ScriptMeter::alloc) and every native recursion — a call, a compiler recursion, a
// backtracking step of the regular expression matcher — through the one hook Kestrel adds to
// Duktape's configuration (DUK_USE_NATIVE_STACK_CHECK, cmake/duktape/duk_config.h.in, calling
// kestrel_duk_budget_check). A loop iteration costs two operations (the tick, and the hook's count
// of the native call to it). The count is of operations, not time: deterministic on any machine.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace kestrel::hcsm::detail {

/// Name of the global native function the rewritten code calls.
inline constexpr const char* kTickFunction = "__kestrel_tick__";

/// Rewrites `src` (ES5 as Duktape 2.7 reads it): `while (c)` becomes `while (T() && (c))` (do-while
/// tails too), `for (i; c; u)` becomes `for (i; T() && (c); u)` (an empty condition becomes `T()`), and
/// the body of every `function` starts with `T();` (after a "use strict"-style directive prologue).
/// Strings, comments and regular expression literals are copied untouched. `for (k in o)` is left
/// as it is (finite). Code that does not lex is returned as it is (Duktape reports the error).
std::string instrument_ecmascript(std::string_view src);

/// What the tick function, Duktape's allocator and its native recursion hook share for one heap (the
/// heap's udata). While `armed` (inside a protected call: an evaluation), every allocation and every
/// native recursion costs one operation of the budget as a tick does — so a native built-in that
/// allocates or recurses as it works, like a backtracking regular expression, cannot outrun the
/// budget (Debian's Duktape alone stops a regexp only after 1e9 steps) — and an allocation that would take the
/// heap over `heap_limit` bytes fails; Duktape turns either failure into a RangeError inside the
/// evaluation. Outside an evaluation nothing fails (Duktape would abort on an unprotected failure).
struct ScriptMeter {
  uint64_t ticks_left = 0;
  bool spent = false;      // the operation budget ran out in this evaluation
  bool armed = false;
  uint64_t heap_bytes = 0;
  uint64_t heap_limit = 0;  // 0: none
  bool heap_full = false;   // an allocation was refused for the heap limit in this evaluation

  /// Duktape's duk_alloc_function / duk_realloc_function / duk_free_function over malloc.
  static void* alloc(void* udata, size_t size);
  static void* realloc(void* udata, void* ptr, size_t size);
  static void free(void* udata, void* ptr);

  /// Arms the meter for one protected call.
  struct Armed {
    explicit Armed(ScriptMeter& m) : m_(m) { m_.armed = true; }
    ~Armed() { m_.armed = false; }
    Armed(const Armed&) = delete;
    Armed& operator=(const Armed&) = delete;
    ScriptMeter& m_;
  };
};

}  // namespace kestrel::hcsm::detail
