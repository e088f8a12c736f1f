// kestrel traffic --roads R (--tracks TRACKS.csv | --matched MATCHED.csv) [--chronicles FILE...]
//                 [--events OUT.jsonl] [--explain] [--strict]
// Geolocated tracks + a road network -> recognised traffic events as JSON lines (docs/REASONING.md).
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/gis/map_matching.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/reasoning/chronicle.hpp"
#include "kestrel/reasoning/csv_input.hpp"
#include "kestrel/reasoning/event_json.hpp"
#include "kestrel/reasoning/traffic.hpp"
#include "kestrel/reasoning/traffic_gis.hpp"

namespace kestrel::cli {
namespace {

constexpr const char* kUsage =
    "usage: kestrel traffic --roads R (--tracks TRACKS.csv | --matched MATCHED.csv)\n"
    "                       [--chronicles FILE...] [--events OUT.jsonl] [--explain] [--strict]\n"
    "  R: .sqlite, .osm, .osm.pbf or .geojson road network\n"
    "  TRACKS.csv: header with t,track_id,lat,lon (rows sorted by time within each track)\n"
    "  MATCHED.csv: output of `kestrel gis match` (optional columns crossing_id, lat, lon)\n"
    "  --chronicles: chronicle files (default: the standard traffic chronicles)\n"
    "  --events: write events there instead of stdout; --explain: add \"because\" to each event\n"
    "  --strict: a malformed CSV row is fatal (default: reported with its line number and skipped)\n"
    "exit status: 0 ok, 1 failed, 2 bad usage or input\n";

void report_issues(const std::string& path, const std::vector<reasoning::CsvIssue>& issues) {
  constexpr std::size_t kShown = 20;
  for (std::size_t i = 0; i < issues.size() && i < kShown; ++i)
    std::fprintf(stderr, "%s:%d: warning: %s (row skipped)\n", path.c_str(), issues[i].line, issues[i].what.c_str());
  if (issues.size() > kShown)
    std::fprintf(stderr, "%s: warning: %zu more malformed rows skipped\n", path.c_str(), issues.size() - kShown);
}

// The longest usual fix interval among the tracks (each track's mean step over the whole file, gaps
// left out as in next_sample_interval; tracks with fewer than 5 steps ignored): the matcher holds a
// result back for `lag` fixes.
double slowest_fix_interval(const std::vector<reasoning::TrackRow>& rows) {
  struct Steps {
    double last_t = 0, sum = 0;
    int n = -1;
  };
  std::unordered_map<std::string, Steps> per_track;
  for (const auto& r : rows) {
    Steps& s = per_track[r.track];
    const double dt = r.t_s - s.last_t;
    if (s.n >= 0 && dt > 0 && dt <= reasoning::kMaxSampleStepS) {
      s.sum += dt;
      ++s.n;
    } else if (s.n < 0) {
      s.n = 0;
    }
    s.last_t = r.t_s;
  }
  double slowest = 0;
  for (const auto& [id, s] : per_track)
    if (s.n >= 5) slowest = std::max(slowest, s.sum / s.n);
  return slowest;
}

}  // namespace

int cmd_traffic(const Words& words) {
  using namespace kestrel::reasoning;
  Args a(words, {"roads", "tracks", "matched", "chronicles", "events"}, {"explain", "strict"});
  if (a.help()) {
    std::fputs(kUsage, stdout);
    return kExitOk;
  }
  if (!a.positionals().empty()) throw UsageError("unexpected argument '" + a.positionals()[0] + "'\n" + kUsage);
  auto roads = a.get("roads");
  auto tracks = a.get("tracks");
  auto matched = a.get("matched");
  if (!roads) throw UsageError(std::string("--roads is required\n") + kUsage);
  if (!tracks == !matched) throw UsageError(std::string("give exactly one of --tracks and --matched\n") + kUsage);
  const bool explain = a.flag("explain"), strict = a.flag("strict");

  gis::RoadNetwork net;
  try {
    net = gis::load_road_network(*roads);
  } catch (const gis::GisError& e) {
    throw InputError(e.what());
  }
  SymbolTable sym;
  RoadContext ctx = make_road_context(net, sym);

  ChronicleSet set;
  const Vocabulary vocab = traffic_vocabulary();
  try {
    auto files = a.all("chronicles");
    if (files.empty()) parse_chronicles(standard_traffic_chronicles(), "traffic.chron (built in)", vocab, sym, set);
    for (const auto& f : files) load_chronicle_file(f, vocab, sym, set);
    finalize_chronicles(set, vocab);
  } catch (const ChronicleError& e) {
    throw InputError(e.what());
  }

  std::FILE* out = stdout;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> owned(nullptr, &std::fclose);
  if (auto path = a.get("events")) {
    owned.reset(std::fopen(path->c_str(), "w"));
    if (!owned) throw InputError(*path + ": cannot open for writing");
    out = owned.get();
  }

  CsvRead<TrackRow> track_rows;
  if (tracks) {
    try {
      track_rows = parse_track_rows(read_text_file(*tracks), *tracks, strict);
    } catch (const CsvError& e) {
      throw InputError(e.what());
    }
  }
  // The reorder bound must cover the delay of the GIS feed at the tracks' rate (the matcher's decision
  // lag, its grouping of high-rate fixes, the flush of a silent track), or matched positions arrive
  // "late".
  TrafficConfig config;
  if (tracks)
    config.reorder.max_delay_s = std::max(config.reorder.max_delay_s,
                                          gis_feed_delay_s(gis::MatcherConfig{}, slowest_fix_interval(track_rows.rows)));
  TrafficPipeline pipe(ctx, sym, set, config);
  EventWriter writer(set, sym, [&](Symbol c) -> const std::vector<Symbol>& { return pipe.tracks_of(c); });
  std::uint64_t late_reported = 0;
  pipe.on_late([&](const RoadPosition& p) {
    if (++late_reported <= 10)
      std::fprintf(stderr, "kestrel traffic: warning: late position of track %s at t=%.3f (beyond the reorder bound)\n",
                   sym.text(p.track).c_str(), p.t_s);
  });
  std::map<std::string, std::uint64_t> counts;
  std::vector<Event> events;
  auto drain = [&] {
    for (const auto& e : events) {
      if (!writer.reportable(e)) continue;
      ++counts[sym.text(e.name)];
      std::string line = writer.to_json(e, explain);
      line += '\n';
      std::fwrite(line.data(), 1, line.size(), out);
    }
    events.clear();
  };

  std::size_t rows = 0, skipped = 0;
  Progress progress("traffic");
  try {
    if (tracks) {
      const auto& read = track_rows;
      report_issues(*tracks, read.issues);
      rows = read.rows.size();
      skipped = read.issues.size();
      GisMatchFeed feed(net, sym);
      std::vector<RoadPosition> positions;
      for (std::size_t i = 0; i < read.rows.size(); ++i) {
        const auto& r = read.rows[i];
        positions.clear();
        feed.push(r.t_s, sym.intern(r.track), r.lat_deg, r.lon_deg, positions);
        for (const auto& p : positions) pipe.push(p, events);
        drain();
        if ((i & 4095) == 0) progress.update(static_cast<double>(i) / static_cast<double>(read.rows.size()));
      }
      positions.clear();
      feed.flush(positions);
      for (const auto& p : positions) pipe.push(p, events);
    } else {
      auto read = parse_matched_rows(read_text_file(*matched), *matched, strict);
      report_issues(*matched, read.issues);
      rows = read.rows.size();
      skipped = read.issues.size();
      for (const auto& r : read.rows) {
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
  } catch (const CsvError& e) {
    throw InputError(e.what());
  }
  pipe.finish(events);
  drain();
  progress.finish();
  if (std::fflush(out) != 0) throw std::runtime_error("writing the events failed");

  const auto& st = pipe.stats();
  const auto& es = pipe.engine_stats();
  std::string summary = "{\"positions\":" + std::to_string(rows) + ",\"skipped_rows\":" + std::to_string(skipped) +
                        ",\"late\":" + std::to_string(st.late) + ",\"outliers\":" + std::to_string(st.outliers) +
                        ",\"off_road\":" + std::to_string(st.off_road) + ",\"cars\":" + std::to_string(st.cars) +
                        ",\"relinks\":" + std::to_string(st.relinks) + ",\"unlinks\":" + std::to_string(st.unlinks) +
                        ",\"primitive_events\":" + std::to_string(st.primitive_events) +
                        ",\"partial_instances_peak\":" + std::to_string(es.peak_live) + ",\"events\":{";
  bool first = true;
  for (const auto& [k, v] : counts) {
    summary += (first ? "\"" : ",\"") + k + "\":" + std::to_string(v);
    first = false;
  }
  summary += "}}";
  std::fprintf(stderr, "kestrel traffic: %s\n", summary.c_str());
  return kExitOk;
}

}  // namespace kestrel::cli
