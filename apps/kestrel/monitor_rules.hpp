// Execution-monitoring rules from the command line: `--monitor 'NAME: FORMULA'` and `--monitors FILE`
// (one `NAME: FORMULA` per line, '#' comments), for the commands that fly (mission run, sim serve).
#pragma once

#include <string>
#include <vector>

#include "cli.hpp"
#include "kestrel/kernel/monitor_rule.hpp"

namespace kestrel::cli {

/// "NAME: FORMULA" -> rule; `origin` names the place for errors (file:line or the option). InputError
/// when there is no ':' or no name or formula.
kernel::MonitorRule parse_monitor_rule(const std::string& text, const std::string& origin, int first_column);
/// The rules of a file, each with its file:line origin; InputError when unreadable or malformed.
std::vector<kernel::MonitorRule> read_monitor_rules(const std::string& path);
/// Appends the rules of every --monitors FILE, then of every --monitor option, to `out`.
void add_monitor_rules(const Args& args, std::vector<kernel::MonitorRule>& out);

}  // namespace kestrel::cli
