// kestrel chronicle: not built yet — see issue 5. Replaced by the real command when that issue lands.
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_chronicle(const Words&) {
  std::fprintf(stderr, "kestrel chronicle: not available in this build yet (issue 5)\n");
  return kExitJobFailed;
}

}  // namespace kestrel::cli
