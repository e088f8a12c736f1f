// kestrel chronicle check FILE... | kestrel chronicle vocabulary
// Loads chronicle files against the traffic pipeline's primitive events and reports the first error as
// file:line:col, or what each file defines.
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/traffic/pipeline.hpp"

namespace kestrel::cli {
namespace {
constexpr const char* kUsage =
    "usage: kestrel chronicle check FILE...   check chronicle files (all loaded into one set)\n"
    "       kestrel chronicle vocabulary      list the primitive events chronicles may use\n"
    "exit status: 0 ok, 2 bad usage or a file with errors (file:line:col: message on stderr)\n";
}

int cmd_chronicle(const Words& words) {
  using namespace kestrel::reasoning;
  using traffic::traffic_primitives;
  using traffic::traffic_vocabulary;
  Args a(words, {}, {});
  const auto& pos = a.positionals();
  if (a.help() || pos.empty()) {
    std::fputs(kUsage, a.help() ? stdout : stderr);
    return a.help() ? kExitOk : kExitBadInput;
  }
  const Vocabulary vocab = traffic_vocabulary();
  if (pos[0] == "vocabulary") {
    for (const auto& s : traffic_primitives()) {
      std::string args;
      for (const auto& x : s.args) args += (args.empty() ? "" : ", ") + x;
      std::printf("%s(%s)\n", s.name.c_str(), args.c_str());
    }
    return kExitOk;
  }
  if (pos[0] != "check") throw UsageError("unknown verb '" + pos[0] + "'\n" + kUsage);
  if (pos.size() < 2) throw UsageError(std::string("check needs at least one FILE\n") + kUsage);
  SymbolTable sym;
  ChronicleSet set;
  std::vector<std::size_t> first_of_file;
  // A ChronicleError is a core::InputError: the CLI's one catch reports it (file:line:col) with exit 2.
  for (std::size_t i = 1; i < pos.size(); ++i) {
    first_of_file.push_back(set.chronicles.size());
    load_chronicle_file(pos[i], vocab, sym, set);
  }
  finalize_chronicles(set, vocab);
  std::map<std::string, std::vector<std::string>> per_file;
  for (const auto& c : set.chronicles) per_file[c.file].push_back(c.name + (c.is_private ? " (private)" : ""));
  for (std::size_t i = 1; i < pos.size(); ++i) {
    const auto& names = per_file[pos[i]];
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    std::printf("%s: ok, %zu chronicle%s: %s\n", pos[i].c_str(), names.size(), names.size() == 1 ? "" : "s", list.c_str());
  }
  return kExitOk;
}

}  // namespace kestrel::cli
