// Where a traffic event happened, the one rule every producer of events uses (`kestrel traffic`, the
// online reasoning on the fleet bus, `kestrel mission traffic`): a crossing's events at the crossing's
// centre, the others where their first car was observed at the event's end (an overtake: the overtaker
// as it was in front); for matched input without lat/lon, the car's place on its road.
#pragma once

#include "kestrel/traffic/event_json.hpp"

namespace kestrel::gis {
class RoadNetwork;
}

namespace kestrel::traffic {

class TrafficPipeline;

/// An EventWriter::Where for events of `pipe` on `net` (crossing ids are interned in `symbols` now).
/// `net` and `pipe` must outlive the function returned.
EventWriter::Where event_place(const gis::RoadNetwork& net, SymbolTable& symbols, const TrafficPipeline& pipe);

}  // namespace kestrel::traffic
