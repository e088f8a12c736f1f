// Renders a road network to a PNG (OpenCV) so a person can check an import: roads drawn to their
// width and coloured by class, one-way roads marked with arrows, crossings filled and outlined.
#pragma once

#include <string>

#include "kestrel/gis/road_network.hpp"

namespace kestrel::gis {

struct RenderOptions {
  int size_px = 2000;       ///< longer side of the image
  bool label_crossings = false;
};

/// Writes the PNG; throws GisError when the file cannot be written or the network is empty.
void render_png(const RoadNetwork& net, const std::string& path, const RenderOptions& options = {});

}  // namespace kestrel::gis
