// kestrel traffic: not built yet — see issue 5. Replaced by the real command when that issue lands.
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_traffic(const Words&) {
  std::fprintf(stderr, "kestrel traffic: not available in this build yet (issue 5)\n");
  return kExitJobFailed;
}

}  // namespace kestrel::cli
