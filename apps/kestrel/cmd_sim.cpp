// kestrel sim: not built yet — see issue 6. Replaced by the real command when that issue lands.
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_sim(const Words&) {
  std::fprintf(stderr, "kestrel sim: not available in this build yet (issue 6)\n");
  return kExitJobFailed;
}

}  // namespace kestrel::cli
