// Execution monitoring on the flight node (flight_node.hpp, "Execution monitoring"): the rules, in
// metric temporal logic (reasoning/mtl.hpp), over the node's signals and in.<state> for every chart
// state, stepped once per tick. Checks the rules when loaded (names, syntax; optional rules naming a
// state the chart lacks are left out) and keeps the violations (the first kMaxKept) and their count.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kestrel/kernel/monitor_rule.hpp"

namespace kestrel::reasoning {
class MtlRuleSet;
struct MtlViolation;
}  // namespace kestrel::reasoning

namespace kestrel::kernel::detail {

class ExecutionMonitor {
 public:
  static constexpr std::size_t kMaxKept = 10000;
  /// `signals`: the node's signal names; `state_ids`: the chart's states (signals in.<id> after them).
  /// Throws MonitorRuleError for a bad rule. With no rules, step() does nothing.
  ExecutionMonitor(const std::vector<MonitorRule>& rules, std::vector<std::string> signals,
                   std::vector<std::string> state_ids);
  ~ExecutionMonitor();
  bool empty() const { return !rules_; }
  /// Where the caller writes this tick's values: the signals, then 1/0 per state in.<id>.
  std::vector<double>& values() { return values_; }
  const std::vector<std::string>& state_ids() const { return state_ids_; }
  /// Steps every rule at `t_s` on values(); returns the violations found in this tick.
  const std::vector<MonitorViolation>& step(double t_s);

  const std::vector<MonitorViolation>& violations() const { return kept_; }
  std::uint64_t violation_count() const { return count_; }
  const std::vector<MonitorRule>& rules() const { return active_; }

 private:
  bool names_missing_state(const std::string& formula) const;
  std::unique_ptr<reasoning::MtlRuleSet> rules_;
  std::vector<std::string> state_ids_;
  std::vector<double> values_;
  std::vector<reasoning::MtlViolation> fresh_;
  std::vector<MonitorViolation> fresh_out_, kept_;
  std::uint64_t count_ = 0;
  std::vector<MonitorRule> active_;
};

}  // namespace kestrel::kernel::detail
