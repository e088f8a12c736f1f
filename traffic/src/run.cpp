// One traffic run from files to events (run.hpp): the assembly `kestrel traffic` uses.
#include "kestrel/traffic/run.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "kestrel/gis/map_matching.hpp"
#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/traffic/event_json.hpp"
#include "kestrel/traffic/event_place.hpp"
#include "kestrel/traffic/gis_feed.hpp"

namespace kestrel::traffic {
namespace {

// The longest usual fix interval among the tracks (each track's mean step over the whole file, gaps
// left out as in next_sample_interval; tracks with fewer than 5 steps ignored): the matcher holds a
// result back for `lag` fixes.
double slowest_fix_interval(const std::vector<gis::TrackRow>& rows) {
  struct Steps {
    double last_t = 0, sum = 0;
    int n = -1;
  };
  std::unordered_map<std::string, Steps> per_track;
  for (const auto& r : rows) {
    Steps& s = per_track[r.obs.track_id];
    const double dt = r.obs.t_s - s.last_t;
    if (s.n >= 0 && dt > 0 && dt <= kMaxSampleStepS) {
      s.sum += dt;
      ++s.n;
    } else if (s.n < 0) {
      s.n = 0;
    }
    s.last_t = r.obs.t_s;
  }
  double slowest = 0;
  for (const auto& [id, s] : per_track)
    if (s.n >= 5) slowest = std::max(slowest, s.sum / s.n);
  return slowest;
}

// Rows in time order (stable: ties keep file order), as the pipeline and the feed need them.
template <class Row, class T>
void sort_by_time(std::vector<Row>& rows, T time) {
  std::stable_sort(rows.begin(), rows.end(), [&](const Row& a, const Row& b) { return time(a) < time(b); });
}

template <class Rows>
void report_skipped(const Rows& read, const TrafficSinks& sinks) {
  if (sinks.skipped_row)
    for (const auto& e : read.skipped) sinks.skipped_row(e);
}

}  // namespace

std::string TrafficRunReport::summary_json() const {
  nlohmann::ordered_json j;
  j["positions"] = rows;
  j["skipped_rows"] = skipped_rows;
  j["late"] = stats.late;
  j["outliers"] = stats.outliers;
  j["off_road"] = stats.off_road;
  j["cars"] = stats.cars;
  j["relinks"] = stats.relinks;
  j["unlinks"] = stats.unlinks;
  j["primitive_events"] = stats.primitive_events;
  j["partial_instances_peak"] = engine.peak_live;
  j["events"] = nlohmann::ordered_json::object();
  for (const auto& [name, n] : events) j["events"][name] = n;
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

TrafficRunReport run(const TrafficRunOptions& o, const TrafficSinks& sinks) {
  const bool tracks = !o.tracks.empty();
  if (tracks == !o.matched.empty()) throw std::invalid_argument("traffic::run: give exactly one of tracks and matched");
  gis::RoadNetwork loaded;
  if (!o.network) {
    try {
      loaded = gis::load_road_network(o.roads);
    } catch (const gis::GisError& e) {
      throw TrafficInputError(e.what());
    }
  }
  const gis::RoadNetwork& net = o.network ? *o.network : loaded;
  SymbolTable sym;
  RoadContext ctx = make_road_context(net, sym);

  ChronicleSet set;
  const Vocabulary vocab = traffic_vocabulary();
  if (o.chronicle_files.empty())
    reasoning::parse_chronicles(standard_traffic_chronicles(), "traffic.chron (built in)", vocab, sym, set);
  for (const auto& f : o.chronicle_files) reasoning::load_chronicle_file(f, vocab, sym, set);
  reasoning::finalize_chronicles(set, vocab);

  const std::string& source = tracks ? o.tracks : o.matched;
  const std::string text = o.input_text.empty() ? gis::read_text_file(source) : std::string();
  const std::string_view input = o.input_text.empty() ? std::string_view(text) : std::string_view(o.input_text);
  TrafficRunReport report;
  gis::CsvRows<gis::TrackRow> track_rows;
  gis::CsvRows<gis::MatchedRow> matched_rows;
  if (tracks) {
    track_rows = gis::parse_track_rows(input, source, o.csv);
    sort_by_time(track_rows.rows, [](const gis::TrackRow& r) { return r.obs.t_s; });
    report_skipped(track_rows, sinks);
    report.rows = track_rows.rows.size();
    report.skipped_rows = track_rows.skipped.size();
  } else {
    matched_rows = gis::parse_matched_rows(input, source, o.csv);
    sort_by_time(matched_rows.rows, [](const gis::MatchedRow& r) { return r.t_s; });
    report_skipped(matched_rows, sinks);
    report.rows = matched_rows.rows.size();
    report.skipped_rows = matched_rows.skipped.size();
  }

  // The reorder bound must cover the delay of the GIS feed at the tracks' rate (the matcher's decision
  // lag, its grouping of high-rate fixes, the flush of a silent track), or matched positions arrive
  // "late".
  TrafficConfig config = o.config;
  if (tracks && o.fit_reorder_to_tracks)
    config.reorder.max_delay_s = std::max(config.reorder.max_delay_s,
                                          gis_feed_delay_s(gis::MatcherConfig{}, slowest_fix_interval(track_rows.rows)));
  TrafficPipeline pipe(ctx, sym, set, config);
  EventWriter writer(set, sym, [&](Symbol c) -> const std::vector<Symbol>& { return pipe.tracks_of(c); });
  writer.set_where(event_place(net, sym, pipe));
  if (sinks.late) pipe.on_late([&](const RoadPosition& p) { sinks.late(sym.text(p.track), p.t_s); });
  if (sinks.ready) sinks.ready();
  std::vector<Event> events;
  auto drain = [&] {
    for (const auto& e : events) {
      if (!writer.reportable(e)) continue;
      ++report.events[sym.text(e.name)];
      if (sinks.event) sinks.event(writer.to_json(e, o.explain));
    }
    events.clear();
  };

  if (tracks) {
    const auto& rows = track_rows.rows;
    GisMatchFeed feed(net, sym);
    std::vector<RoadPosition> positions;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i].obs;
      positions.clear();
      feed.push(r.t_s, sym.intern(r.track_id), r.lat_deg, r.lon_deg, positions);
      for (const auto& p : positions) pipe.push(p, events);
      drain();
      if ((i & 4095) == 0 && sinks.progress) sinks.progress(static_cast<double>(i) / static_cast<double>(rows.size()));
    }
    positions.clear();
    feed.flush(positions);
    for (const auto& p : positions) pipe.push(p, events);
  } else {
    for (const auto& r : matched_rows.rows) {
      RoadPosition p;
      p.t_s = r.t_s;
      p.track = sym.intern(r.track);
      if (!r.road.empty()) {
        p.road = sym.intern(r.road);
        p.direction = r.forward ? TravelDirection::kForward : TravelDirection::kBackward;
      }
      p.s_m = r.s_m;
      p.offset_m = r.offset_m;
      p.lane = r.lane;
      if (r.in_crossing) p.crossing = sym.intern(r.crossing);
      p.p = r.p;
      if (r.has_position) {
        auto e = net.to_local({r.lat_deg, r.lon_deg, 0});
        p.e_m = e.e_m;
        p.n_m = e.n_m;
      }
      pipe.push(p, events);
      drain();
    }
  }
  pipe.finish(events);
  drain();
  if (sinks.progress) sinks.progress(1.0);
  report.stats = pipe.stats();
  report.engine = pipe.engine_stats();
  return report;
}

}  // namespace kestrel::traffic
