// Execution-monitoring rules from the command line (monitor_rules.hpp).
#include "monitor_rules.hpp"

#include <fstream>

namespace kestrel::cli {

kernel::MonitorRule parse_monitor_rule(const std::string& text, const std::string& origin, int first_column) {
  const auto colon = text.find(':');
  const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  if (colon == std::string::npos)
    throw InputError(origin + ": expected 'NAME: FORMULA', got '" + text + "'");
  std::size_t a = 0, b = colon;
  while (a < b && blank(text[a])) ++a;
  while (b > a && blank(text[b - 1])) --b;
  std::size_t f = colon + 1;
  while (f < text.size() && blank(text[f])) ++f;
  if (a == b) throw InputError(origin + ": the rule has no name before ':'");
  if (f >= text.size()) throw InputError(origin + ": the rule '" + text.substr(a, b - a) + "' has no formula");
  kernel::MonitorRule r;
  r.name = text.substr(a, b - a);
  r.formula = text.substr(f);
  r.origin = origin;
  r.origin_column = first_column + static_cast<int>(f);
  return r;
}

std::vector<kernel::MonitorRule> read_monitor_rules(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read the monitoring rules");
  std::vector<kernel::MonitorRule> rules;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    std::string body = line.substr(0, line.find('#'));
    if (body.find_first_not_of(" \t\r") == std::string::npos) continue;
    rules.push_back(parse_monitor_rule(body, path + ":" + std::to_string(n), 1));
  }
  return rules;
}

void add_monitor_rules(const Args& args, std::vector<kernel::MonitorRule>& out) {
  for (const auto& file : args.all("monitors"))
    for (auto& r : read_monitor_rules(file)) out.push_back(std::move(r));
  for (const auto& text : args.all("monitor")) out.push_back(parse_monitor_rule(text, "--monitor '" + text + "'", 1));
}

}  // namespace kestrel::cli
