// kestrel mission: placeholder until the skeleton mission lands (issue 2).
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {
int cmd_mission(const Words&) {
  std::fprintf(stderr, "kestrel mission: not available yet\n");
  return kExitJobFailed;
}
}  // namespace kestrel::cli
