// Execution monitoring on the flight node (see monitoring.hpp).
#include "monitoring.hpp"

#include <algorithm>
#include <cctype>

#include "kestrel/reasoning/mtl.hpp"

namespace kestrel::kernel::detail {

ExecutionMonitor::ExecutionMonitor(const std::vector<MonitorRule>& rules, std::vector<std::string> signals,
                                   std::vector<std::string> state_ids)
    : state_ids_(std::move(state_ids)) {
  if (rules.empty()) return;
  std::vector<std::string> names = std::move(signals);
  for (const auto& id : state_ids_) names.push_back("in." + id);
  rules_ = std::make_unique<reasoning::MtlRuleSet>(names);
  for (const auto& r : rules) {
    if (r.optional && names_missing_state(r.formula)) continue;
    const bool good_name = !r.name.empty() && std::all_of(r.name.begin(), r.name.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
    const std::string where = r.origin.empty() ? std::string() : r.origin + ": ";
    if (!good_name)
      throw MonitorRuleError(where + "monitor rule '" + r.name + "': a name is letters, digits, '_', '-' or '.'");
    try {
      rules_->add(r.name, r.formula);
    } catch (const reasoning::MtlParseError& e) {
      const std::string at = r.origin.empty() ? "column " + std::to_string(e.column) + ": "
                                              : r.origin + ":" + std::to_string(r.origin_column + e.column - 1) + ": ";
      std::string why = e.what();  // "col N: what was expected": the column is in `at` already
      if (why.rfind("col ", 0) == 0 && why.find(": ") != std::string::npos) why = why.substr(why.find(": ") + 2);
      throw MonitorRuleError(at + "monitor rule '" + r.name + "': " + why);
    }
    active_.push_back(r);
  }
  values_.assign(names.size(), 0.0);
}

ExecutionMonitor::~ExecutionMonitor() = default;

// Does the formula name a chart state (in.<id>) the chart does not have?
bool ExecutionMonitor::names_missing_state(const std::string& f) const {
  const auto ident = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.'; };
  for (std::size_t i = f.find("in."); i != std::string::npos; i = f.find("in.", i + 1)) {
    if (i > 0 && ident(f[i - 1])) continue;
    std::size_t j = i + 3;
    while (j < f.size() && ident(f[j])) ++j;
    if (std::find(state_ids_.begin(), state_ids_.end(), f.substr(i + 3, j - i - 3)) == state_ids_.end()) return true;
  }
  return false;
}

const std::vector<MonitorViolation>& ExecutionMonitor::step(double t_s) {
  fresh_out_.clear();
  if (!rules_) return fresh_out_;
  fresh_.clear();
  rules_->step(t_s, values_, fresh_);
  for (const auto& v : fresh_) {
    ++count_;
    if (kept_.size() < kMaxKept) kept_.push_back({v.name, v.t_s});
    fresh_out_.push_back({v.name, v.t_s});
  }
  return fresh_out_;
}

}  // namespace kestrel::kernel::detail
