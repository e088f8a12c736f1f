// The areas of the `kestrel` CLI. Each area lives in its own cmd_<area>.cpp and receives the words
// after `kestrel <area>`; it returns an exit status (cli.hpp) and may throw UsageError/InputError.
#pragma once

#include <string>
#include <vector>

namespace kestrel::cli {

using Words = std::vector<std::string>;

int cmd_mission(const Words& words);    // mission run
int cmd_hcsm(const Words& words);       // hcsm run|check|dot|test|bench
int cmd_gis(const Words& words);        // gis import|info|export|match
int cmd_traffic(const Words& words);    // traffic
int cmd_chronicle(const Words& words);  // chronicle check
int cmd_sim(const Words& words);        // sim serve
int cmd_fleet(const Words& words);      // fleet watch
int cmd_kernel(const Words& words);     // kernel run
int cmd_station(const Words& words);    // station (cmd_station.cpp: the web ground station)
int cmd_vision(const Words& words);     // vision detect|calibrate|geolocate|render|markers
int vision_calibrate(const Words& words);  // vision calibrate (cmd_vision_geo.cpp)
int vision_geolocate(const Words& words);  // vision geolocate (cmd_vision_geo.cpp)
int vision_render(const Words& words);     // vision render (cmd_vision_geo.cpp)
int vision_markers(const Words& words);    // vision markers (cmd_vision_markers.cpp)

}  // namespace kestrel::cli
