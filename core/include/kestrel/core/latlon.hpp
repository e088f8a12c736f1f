// `LAT,LON` in decimal degrees, as the CLI's options and the operator's files write a position.
#pragma once

#include <optional>
#include <string_view>

namespace kestrel::core {

struct LatLon {
  double lat_deg = 0, lon_deg = 0;
};

/// Parses "LAT,LON" (spaces around either number allowed). nullopt unless both are finite numbers
/// with |lat| <= 90 and |lon| <= 180 and nothing else follows.
std::optional<LatLon> parse_latlon(std::string_view text);

/// Parses one finite decimal number, the whole of `text` (surrounding spaces allowed).
std::optional<double> parse_number(std::string_view text);

}  // namespace kestrel::core
