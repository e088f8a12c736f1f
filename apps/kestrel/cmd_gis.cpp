// kestrel gis: not built yet — see issue 4. Replaced by the real command when that issue lands.
#include <cstdio>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_gis(const Words&) {
  std::fprintf(stderr, "kestrel gis: not available in this build yet (issue 4)\n");
  return kExitJobFailed;
}

}  // namespace kestrel::cli
