// kestrel hcsm: not built yet — see issue 3. Replaced by the real command when that issue lands.
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_hcsm(const Words&) {
  std::fprintf(stderr, "kestrel hcsm: not available in this build yet (issue 3)\n");
  return kExitJobFailed;
}

}  // namespace kestrel::cli
