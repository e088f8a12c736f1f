// The adapter from kestrel::gis to the traffic pipeline — the one place where the pipeline meets GIS types:
// network facts (lanes, limits, crossings, turn classes from the topology) and online map matching of
// raw track positions into RoadPositions.
#pragma once

#include <deque>
#include <memory>
#include <unordered_map>
#include <vector>

#include "kestrel/gis/map_matching.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/traffic/road_position.hpp"

namespace kestrel::traffic {

struct RoadContextOptions {
  /// A crossing area that the network derives from its road lines (no polygon in the input: OSM, a
  /// GeoJSON of lines) covers only the square where the carriageways meet, about the road's width
  /// across; a junction as drivers use it (and as SUMO draws it) reaches to the stop lines, past the kerb
  /// corners — about twice that. Such an area is grown outwards by this much (metres; the corner radius
  /// of a minor junction). Explicit polygons are taken as they are.
  double derived_crossing_margin_m = 4;
};

/// Static facts of a loaded network, with road and crossing ids interned in `symbols`.
RoadContext make_road_context(const gis::RoadNetwork& net, SymbolTable& symbols, const RoadContextOptions& options = {});

/// Map-matches raw positions (time-ordered per track) into RoadPositions, emitted per track in order
/// with the matcher's lag. The network must outlive the feed.
/// How long after its fix a position can come out of a GisMatchFeed, for tracks reporting every
/// `fix_interval_s`: the matcher's output delay plus the wait before a silent track is flushed
/// (GisMatchFeed::silent_flush_s, or 2.5 intervals) and the quarter second between flush checks.
/// A reorder buffer after the feed needs at least this bound.
double gis_feed_delay_s(const gis::MatcherConfig& config, double fix_interval_s, double silent_flush_s = 0.5);

class GisMatchFeed {
 public:
  GisMatchFeed(const gis::RoadNetwork& net, SymbolTable& symbols, gis::MatcherConfig config = {});
  /// Observations must come in time order overall (the CLI sorts its input). A track silent for
  /// `silent_flush_s`, or 2.5 of its usual fix intervals if that is longer (a 1 Hz track is not
  /// lost between two fixes), is flushed, so its last positions are not held back by the matcher's lag.
  void push(double t_s, Symbol track, double lat_deg, double lon_deg, std::vector<RoadPosition>& out);
  double silent_flush_s = 0.5;
  void flush(std::vector<RoadPosition>& out);
  std::size_t pending() const { return matcher_.pending(); }

 private:
  void convert(std::vector<RoadPosition>& out);
  const gis::RoadNetwork& net_;
  SymbolTable& sym_;
  gis::OnlineMatcher matcher_;
  std::vector<gis::MatchResult> results_;
  struct Pending {
    double t_s, e_m, n_m;
  };
  std::unordered_map<Symbol, std::deque<Pending>> positions_;
  struct Seen {
    double t_s;         // the track's last fix
    double interval_s;  // its usual fix interval; 0 until it has two
    bool flushed;       // silent since its last flush
  };
  std::unordered_map<Symbol, Seen> last_seen_;
  double next_flush_s_ = -1e300;
  std::vector<Symbol> road_symbols_;
  std::unordered_map<std::string, Symbol> crossing_symbols_;
};

}  // namespace kestrel::traffic
