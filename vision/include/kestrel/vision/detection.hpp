// The value every detector in Kestrel produces and every consumer (geolocation, the saliency map,
// `kestrel vision detect`'s JSON lines) takes: a pixel box with a class and a score. Boxes are in
// pixel coordinates of the frame the detector saw, inclusive (xmin..xmax covers xmax - xmin + 1
// pixels), as the CLI contract writes them.
#pragma once

#include <string>

namespace kestrel::vision {

struct Detection {
  std::string class_name;  ///< "person", "car", "bicycle", "vehicle", ...
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
  double score = 0;  ///< a calibrated probability in [0, 1]

  double centre_x() const { return (xmin + xmax) / 2; }
  double centre_y() const { return (ymin + ymax) / 2; }
  double width_px() const { return xmax - xmin + 1; }
  double height_px() const { return ymax - ymin + 1; }
};

}  // namespace kestrel::vision
