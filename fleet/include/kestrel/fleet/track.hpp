// The data of a `track` message (docs/FLEET.md): one tracked position of a ground vehicle, as a
// vehicle's tracker produced it — {"t":12.3,"track_id":"7","lat":58.39,"lon":15.57,
// "cov_ne_m2":[nn,ne,ee]} (the covariance of north/east in square metres, when the tracker has one).
// The `t,track_id,lat,lon` stream that `kestrel traffic` reads, one row per message.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "kestrel/fleet/message.hpp"

namespace kestrel::fleet {

struct TrackFix {
  double t_s = 0;
  std::string track_id;  ///< 1-64 bytes, no control character, comma or double quote (it fits a CSV cell)
  double lat_deg = 0, lon_deg = 0;
  std::optional<std::array<double, 3>> cov_ne_m2;  ///< [nn, ne, ee]
};

/// The data object's compact JSON text (numbers in the shortest form that reads back the same double).
/// Throws std::invalid_argument for a fix decode_track would refuse.
std::string track_data(const TrackFix& fix);

/// The fix in a decoded `track` message; throws PayloadError (naming the message's topic) when the kind
/// is not track, or the data lacks a finite "t", a valid "track_id", "lat" in [-90, 90] and "lon" in
/// [-180, 180], or has a "cov_ne_m2" that is not three finite numbers with nn, ee >= 0.
TrackFix decode_track(const Message& m);

}  // namespace kestrel::fleet
