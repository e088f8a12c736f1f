// Execution-monitoring rules of the flight node (flight_node.hpp says which signals they see): plain
// values, so task procedures can carry them without the node's headers.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace kestrel::kernel {

/// An execution-monitoring rule: a name (the chart event is monitor.<name>) and a metric temporal logic
/// formula (reasoning/mtl.hpp syntax).
struct MonitorRule {
  MonitorRule() = default;
  MonitorRule(std::string rule_name, std::string rule_formula, bool is_optional = false)
      : name(std::move(rule_name)), formula(std::move(rule_formula)), optional(is_optional) {}
  std::string name;
  std::string formula;
  /// Left out (not an error) when the formula names a chart state in.<id> the chart does not have: for
  /// standard rules that should follow whatever chart the user loads.
  bool optional = false;
  /// Where the rule was written ("rules.txt:3"; empty: nowhere in particular) and the column of the
  /// formula's first character there, for error messages file:line:col.
  std::string origin;
  int origin_column = 1;
};

struct MonitorViolation {
  std::string rule;
  double t_s = 0;  ///< time of the tick whose state violated the rule
};

/// A monitoring rule that does not parse or has a bad name; what() names the rule and the column.
struct MonitorRuleError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace kestrel::kernel
