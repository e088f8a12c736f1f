// TEMPORARY verb table for `kestrel vision` on the vgeo branch, until the detection half's
// cmd_vision.cpp (which owns the table and adds `detect`) is merged; the lead deletes this file then.
#include <cstdio>
#include <string>

#include "cli.hpp"
#include "commands.hpp"

namespace kestrel::cli {

int cmd_vision(const Words& w) {
  const char* usage = "usage: kestrel vision calibrate|geolocate|render [options]   (--help on each)\n";
  if (w.empty() || w[0] == "--help" || w[0] == "-h") {
    std::fputs(usage, w.empty() ? stderr : stdout);
    return w.empty() ? kExitBadInput : kExitOk;
  }
  const Words rest(w.begin() + 1, w.end());
  if (w[0] == "calibrate") return vision_calibrate(rest);
  if (w[0] == "geolocate") return vision_geolocate(rest);
  if (w[0] == "render") return vision_render(rest);
  throw UsageError("unknown verb '" + w[0] + "' (calibrate, geolocate, render)");
}

}  // namespace kestrel::cli
