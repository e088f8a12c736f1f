// Metric temporal logic over state streams, evaluated incrementally by formula progression — the
// execution-monitoring library of Kestrel (the kernel monitors missions with it; anchoring checks the
// normative behaviour of car hypotheses with it). No GIS or traffic types here.
//
// Syntax (full grammar in docs/REASONING.md):
//   formula  := implication
//   implication := disjunction [ "->" implication ]
//   disjunction := conjunction { "||" conjunction }
//   conjunction := binary { "&&" binary }
//   binary   := unary [ ("until" | "since") [interval] binary ]
//   unary    := "!" unary | ("always"|"eventually"|"historically"|"once") [interval] unary | primary
//   primary  := "true" | "false" | "(" formula ")" | term [ cmp term ]
//   term     := NUMBER | SIGNAL | "abs" "(" SIGNAL ")"        cmp := < <= > >= == !=
//   interval := "[" NUMBER "," (NUMBER | "inf") "]"        (seconds, relative to the current state)
// A bare SIGNAL is true when its value is non-zero. Future operators (always, eventually, until) are
// progressed; past operators (historically, once, since) are computed from bounded history and may not
// contain future operators. Without an interval, always/eventually/until range over [0, inf] and
// historically/once/since over the whole past.
//
// Semantics are pointwise over the samples given to `step` (times strictly increasing; equal times are
// treated as a repeated observation). A verdict is final: kViolated as soon as the progressed formula is
// false (the violation is reported at the sample that makes it false), kSatisfied as soon as it is true.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kestrel::reasoning {

/// Limits of a formula: its length, how deep its operators nest (`!`, temporal operators, parentheses,
/// binary operators: parsing, compiling and progressing recurse that deep), and how many future
/// operators nest in one another (each level multiplies the work of progressing the windows at every
/// sample; `always always X` counts once, being `always X`). A formula beyond them is refused with the
/// column where it passes the limit.
inline constexpr std::size_t kMaxFormulaBytes = 65536;
inline constexpr int kMaxFormulaDepth = 128;
inline constexpr int kMaxFutureNesting = 16;

/// A formula text that does not parse; `column` (1-based) is where the problem starts.
struct MtlParseError : std::runtime_error {
  MtlParseError(const std::string& what, int column) : std::runtime_error(what), column(column) {}
  int column;
};

namespace mtl_detail {
struct Compiled;
}

/// A parsed formula over named signals; immutable and cheap to share between monitors.
class MtlFormula {
 public:
  /// Parses `text` over the given signal names (a signal's index in `signals` is its slot in the value
  /// span passed to MtlMonitor::step). Throws MtlParseError naming the column and what was expected.
  static MtlFormula parse(std::string_view text, const std::vector<std::string>& signals);
  const std::string& text() const;

 private:
  friend class MtlMonitor;
  std::shared_ptr<const mtl_detail::Compiled> c_;
};

enum class Verdict : std::uint8_t { kPending, kSatisfied, kViolated };

/// One monitoring run of a formula. Not thread-safe; one per monitored object.
class MtlMonitor {
 public:
  explicit MtlMonitor(MtlFormula formula);
  ~MtlMonitor();
  MtlMonitor(MtlMonitor&&) noexcept;
  MtlMonitor& operator=(MtlMonitor&&) noexcept;

  /// Feeds the state at time t_s (values indexed like the formula's signals). Returns the verdict after
  /// this state; once final it stays final until reset(). Samples with t_s earlier than the previous one
  /// are ignored and counted in out_of_order().
  Verdict step(double t_s, std::span<const double> values);
  Verdict verdict() const { return verdict_; }
  /// Time of the sample that made the verdict final (NaN while pending).
  double verdict_t_s() const { return verdict_t_s_; }
  /// Starts again from the original formula; history of past operators is kept unless `clear_history`.
  void reset(bool clear_history = false);
  /// Number of nodes of the current progressed obligation (for tests and memory checks).
  std::size_t obligation_size() const;
  std::uint64_t out_of_order() const { return out_of_order_; }

 private:
  struct State;
  MtlFormula f_;
  std::unique_ptr<State> st_;
  Verdict verdict_ = Verdict::kPending;
  double verdict_t_s_;
  std::uint64_t out_of_order_ = 0;
};

/// Execution monitoring: several named formulas over one state stream; a violation is an event.
struct MtlViolation {
  std::string name;     // the rule's name
  double t_s = 0;       // time of the sample that violated it
};

class MtlRuleSet {
 public:
  explicit MtlRuleSet(std::vector<std::string> signals) : signals_(std::move(signals)) {}
  /// Adds a rule; throws MtlParseError. With `rearm`, a violated rule starts again at the next sample
  /// (a rule like `always alt_m > 10` then reports each new violation episode once).
  void add(std::string name, std::string_view formula, bool rearm = true);
  /// Feeds one state; appends the violations it causes to `out`.
  void step(double t_s, std::span<const double> values, std::vector<MtlViolation>& out);
  const std::vector<std::string>& signals() const { return signals_; }

 private:
  struct Rule {
    std::string name;
    MtlMonitor monitor;
    bool rearm;
    bool armed = true;
  };
  std::vector<std::string> signals_;
  std::vector<Rule> rules_;
};

}  // namespace kestrel::reasoning
