// kestrel gis import|info|export|render|match: the road network store and map matching from the
// command line. Bad usage and bad input exit 2 with a message naming the file and line; a job that
// fails otherwise exits 1.
#include <cstdio>
#include <deque>
#include <filesystem>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/gis/import.hpp"
#include "kestrel/gis/map_matching.hpp"
#include "kestrel/gis/ogr_io.hpp"
#include "kestrel/gis/render.hpp"
#include "kestrel/gis/store.hpp"
#include "kestrel/gis/tracks_csv.hpp"

namespace kestrel::cli {

namespace {

namespace gis = kestrel::gis;

constexpr const char* kUsage =
    "usage: kestrel gis <verb> [options]\n"
    "  import INPUT... --db OUT.sqlite   import .osm/.osm.pbf/.geojson/.gpkg/.shp files (or a directory\n"
    "                                    of shapefiles) into a new store\n"
    "  info --db F                       print {\"roads\",\"lanes\",\"crossings\",\"length_km\",...} as one JSON line\n"
    "  export --db F --geojson OUT       write the network as GeoJSON (roads, crossings)\n"
    "         [--gpkg OUT.gpkg] [--shp DIR]   ... as a GeoPackage (layers roads, crossings) or a Shapefile\n"
    "                                     directory (roads.shp, crossings.shp), for QGIS and other GIS tools\n"
    "         [--png OUT.png] [--size PX]  ... and/or render it to a PNG\n"
    "  render --roads R --png OUT.png [--size PX] [--labels]   render any network file\n"
    "  match --roads R --tracks T.csv --out M.csv   map-match tracks (t,track_id,lat,lon); M.csv:\n"
    "        t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p,road_lat,road_lon (snapped position)\n"
    "        [--radius-m 25] [--sigma-m 5] [--beta-m 10] [--lag 12] [--lag-s 4] [--max-candidates 10] [--max-gap-s 60]\n"
    "        (a fix is decided once --lag newer fixes spanning --lag-s seconds exist)\n"
    "        [--aggregate-s 0.5]  (fixes closer than this are matched as one, each still reported; 0 = off)\n"
    "        [--speed-window 4]  (fixes back for the speed estimate; 0 = off)\n"
    "        [--smooth-s 5]  (along-path smoothing window either side, seconds; 0 = off)\n"
    "        [--backward-tolerance-m 30]  (backward jitter along a road piece linked as negative progress)\n"
    "        [--turn-cost 1.5]  (transition cost of a change of road piece: 0 straight on .. this for a U-turn)\n"
    "        [--heading-weight 2]  (emission cost of a road direction opposite to the motion of the last seconds)\n"
    "        [--u-turn-cost 2]  (extra transition cost of turning round on a road piece)\n"
    "        [--bias-prior-m 2] [--bias-memory-s 300] [--no-bias] [--per-track-bias]  (bias estimation;\n"
    "        --per-track-bias: each track on its own, not also the sensor's bias shared by all tracks)\n"
    "  R is a .sqlite store, .osm, .osm.pbf or .geojson file.\n";

void print_warnings(const gis::ImportReport& rep) {
  if (rep.warnings == 0) return;
  std::fprintf(stderr, "kestrel gis: %zu warning(s), %zu feature(s) skipped\n", rep.warnings, rep.skipped);
  size_t shown = 0;
  for (const auto& m : rep.messages) {
    if (++shown > 10) break;
    std::fprintf(stderr, "  warning: %s\n", m.c_str());
  }
  if (rep.messages.size() > 10) std::fprintf(stderr, "  ... (%zu more)\n", rep.warnings - 10);
}

gis::RoadNetwork load(const std::string& path, gis::ImportReport& rep) {
  try {
    return gis::load_road_network(path, &rep);
  } catch (const gis::GisError& e) {
    throw InputError(e.what());
  }
}

nlohmann::json summary(const gis::RoadNetwork& net) {
  nlohmann::json j;
  j["roads"] = net.roads().size();
  j["lanes"] = net.lanes().size();
  j["crossings"] = net.crossings().size();
  j["length_km"] = std::round(net.length_km() * 1000) / 1000;
  j["nodes"] = net.nodes().size();
  j["edges"] = net.edges().size();
  j["connections"] = net.connections().size();
  return j;
}

int cmd_import(const Words& w) {
  Args a(w, {"db"}, {});
  if (a.help()) { std::fputs(kUsage, stdout); return kExitOk; }
  if (a.positionals().size() < 2) throw UsageError("import needs at least one INPUT file");
  auto db = a.get("db");
  if (!db) throw UsageError("import needs --db OUT.sqlite");
  // Checked before any work: an existing file is replaced only if it is a Kestrel store.
  if (std::filesystem::exists(*db) && !gis::is_kestrel_store(*db))
    throw InputError(*db + ": exists and is not a Kestrel road network store; refusing to overwrite it "
                     "(remove it or choose another --db)");
  gis::RoadNetworkBuilder b;
  gis::ImportReport rep;
  std::string sources;
  for (size_t i = 1; i < a.positionals().size(); ++i) {
    const std::string& in = a.positionals()[i];
    std::string lower = in;
    for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    try {
      if (lower.ends_with(".geojson") || lower.ends_with(".json")) gis::read_geojson_file(in, b, rep);
      else if (lower.ends_with(".osm") || lower.ends_with(".pbf") || lower.ends_with(".osm.gz") || lower.ends_with(".osm.bz2"))
        gis::read_osm(in, b, rep);
      else if (gis::is_ogr_path(in)) gis::read_ogr(in, b, rep);
      else throw UsageError(in + ": unknown input format (expected .osm, .osm.pbf, .geojson, .gpkg, .shp or a directory of shapefiles)");
    } catch (const gis::GisError& e) {
      throw InputError(e.what());
    }
    sources += (sources.empty() ? "" : " ") + in;
  }
  gis::RoadNetwork net = std::move(b).build(rep);
  if (net.roads().empty())
    throw InputError(sources + ": no road found (expected GeoJSON LineString features or OSM ways tagged "
                     "highway=<a vehicle road>; " + std::to_string(rep.skipped) + " feature(s) skipped)");
  try {
    gis::save_sqlite(net, *db, sources);
  } catch (const gis::GisError& e) {
    std::fprintf(stderr, "kestrel gis: %s\n", e.what());
    return kExitJobFailed;
  }
  print_warnings(rep);
  auto j = summary(net);
  j["db"] = *db;
  j["skipped"] = rep.skipped;
  j["warnings"] = rep.warnings;
  std::printf("%s\n", j.dump().c_str());
  return kExitOk;
}

int cmd_info(const Words& w) {
  Args a(w, {"db"}, {});
  if (a.help()) { std::fputs(kUsage, stdout); return kExitOk; }
  auto db = a.get("db");
  if (!db) throw UsageError("info needs --db F");
  gis::ImportReport rep;
  auto net = load(*db, rep);
  std::printf("%s\n", summary(net).dump().c_str());
  return kExitOk;
}

// --png / --size / --labels of export and render.
int render(const gis::RoadNetwork& net, const std::string& png, const Args& a) {
  gis::RenderOptions ro;
  ro.size_px = static_cast<int>(a.number("size", 2000));
  ro.label_crossings = a.flag("labels");
  try { gis::render_png(net, png, ro); } catch (const gis::GisError& e) {
    std::fprintf(stderr, "kestrel gis: %s\n", e.what());
    return kExitJobFailed;
  }
  return kExitOk;
}

int cmd_export(const Words& w) {
  Args a(w, {"db", "geojson", "gpkg", "shp", "png", "size"}, {"labels"});
  if (a.help()) { std::fputs(kUsage, stdout); return kExitOk; }
  auto db = a.get("db");
  if (!db) throw UsageError("export needs --db F");
  auto out = a.get("geojson");
  auto gpkg = a.get("gpkg"), shp = a.get("shp");
  auto png = a.get("png");
  if (!out && !png && !gpkg && !shp) throw UsageError("export needs --geojson OUT, --gpkg OUT.gpkg, --shp DIR and/or --png OUT.png");
  gis::ImportReport rep;
  auto net = load(*db, rep);
  try {
    if (gpkg) gis::write_ogr(net, *gpkg, gis::OgrFormat::geopackage);
    if (shp) gis::write_ogr(net, *shp, gis::OgrFormat::shapefile);
  } catch (const gis::GisError& e) {
    std::fprintf(stderr, "kestrel gis: %s\n", e.what());
    return kExitJobFailed;
  }
  if (out) {
    try {
      core::write_file_atomic(*out, gis::to_geojson(net));  // complete or absent, even if killed
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "kestrel gis: %s\n", e.what());
      return kExitJobFailed;
    }
  }
  return png ? render(net, *png, a) : kExitOk;
}

int cmd_render(const Words& w) {
  Args a(w, {"roads", "db", "png", "size"}, {"labels"});
  if (a.help()) { std::fputs(kUsage, stdout); return kExitOk; }
  auto roads = a.get("roads");
  if (!roads) roads = a.get("db");
  auto png = a.get("png");
  if (!roads || !png) throw UsageError("render needs --roads R and --png OUT.png");
  gis::ImportReport rep;
  return render(load(*roads, rep), *png, a);
}

int cmd_match(const Words& w) {
  Args a(w, {"roads", "tracks", "out", "radius-m", "sigma-m", "beta-m", "lag", "lag-s", "aggregate-s", "max-candidates", "max-gap-s", "speed-window",
                 "smooth-s", "backward-tolerance-m", "turn-cost", "heading-weight",
                 "u-turn-cost", "bias-prior-m", "bias-memory-s"}, {"no-bias", "per-track-bias"});
  if (a.help()) { std::fputs(kUsage, stdout); return kExitOk; }
  auto roads = a.get("roads"), tracks = a.get("tracks"), out = a.get("out");
  if (!roads || !tracks || !out) throw UsageError("match needs --roads R --tracks T.csv --out M.csv");
  gis::MatcherConfig cfg;
  cfg.search_radius_m = a.number("radius-m", cfg.search_radius_m);
  cfg.sigma_m = a.number("sigma-m", cfg.sigma_m);
  cfg.beta_m = a.number("beta-m", cfg.beta_m);
  cfg.lag = static_cast<int>(a.number("lag", cfg.lag));
  cfg.lag_s = a.number("lag-s", cfg.lag_s);
  cfg.aggregate_s = a.number("aggregate-s", cfg.aggregate_s);
  cfg.max_candidates = static_cast<int>(a.number("max-candidates", cfg.max_candidates));
  cfg.max_gap_s = a.number("max-gap-s", cfg.max_gap_s);
  cfg.speed_window = static_cast<int>(a.number("speed-window", cfg.speed_window));
  cfg.smooth_window_s = a.number("smooth-s", cfg.smooth_window_s);
  cfg.backward_tolerance_m = a.number("backward-tolerance-m", cfg.backward_tolerance_m);
  cfg.turn_cost = a.number("turn-cost", cfg.turn_cost);
  cfg.heading_weight = a.number("heading-weight", cfg.heading_weight);
  cfg.u_turn_cost = a.number("u-turn-cost", cfg.u_turn_cost);
  cfg.bias_prior_m = a.number("bias-prior-m", cfg.bias_prior_m);
  cfg.bias_memory_s = a.number("bias-memory-s", cfg.bias_memory_s);
  cfg.bias_estimation = !a.flag("no-bias") && cfg.bias_prior_m > 0;
  cfg.shared_bias = !a.flag("per-track-bias");
  if (!(cfg.search_radius_m > 0) || !(cfg.sigma_m > 0) || !(cfg.beta_m > 0) || cfg.lag < 0 || cfg.max_candidates < 1)
    throw UsageError("match: radius, sigma and beta must be positive, lag >= 0, max-candidates >= 1");
  gis::ImportReport rep;
  auto net = load(*roads, rep);
  std::vector<gis::Observation> obs;
  try {
    obs = gis::read_tracks_csv(*tracks);
  } catch (const gis::GisError& e) {
    throw InputError(e.what());
  }
  gis::OnlineMatcher matcher(net, cfg);
  std::vector<std::string> rows(obs.size());
  std::unordered_map<std::string, std::deque<size_t>> waiting;  // per track: input rows not yet matched
  std::vector<gis::MatchResult> res;
  size_t on_road = 0;
  // The snapped position: the point of the road's geometry at s_m (WGS84; empty off the road), for
  // tools that draw the matched track.
  auto snapped = [&](const gis::MatchResult& m) -> std::string {
    if (!m.on_road()) return ",,";
    const gis::LatLonAlt g = net.to_wgs84(net.point_at(static_cast<std::uint32_t>(m.road_index), m.s_m));
    char buf[64];
    std::snprintf(buf, sizeof buf, ",%.7f,%.7f", g.lat_deg, g.lon_deg);
    return buf;
  };
  auto take = [&]() {
    for (const auto& m : res) {
      auto& q = waiting[m.track_id];
      rows[q.front()] = gis::format_matched_row(m) + snapped(m);
      q.pop_front();
      if (m.on_road()) ++on_road;
    }
    res.clear();
  };
  Progress progress("matching");
  for (size_t i = 0; i < obs.size(); ++i) {
    waiting[obs[i].track_id].push_back(i);
    matcher.push(obs[i], res);
    take();
    if ((i & 4095) == 0) progress.update(static_cast<double>(i) / static_cast<double>(obs.size()));
  }
  matcher.flush(res);
  take();
  progress.finish();
  try {
    core::AtomicFile f(*out);  // complete or absent
    f.write(gis::matched_csv_header());
    f.write(",road_lat,road_lon\n");
    for (const auto& r : rows) {
      f.write(r);
      f.write("\n");
    }
    f.commit();
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "kestrel gis: %s\n", e.what());
    return kExitJobFailed;
  }
  nlohmann::json j;
  j["positions"] = obs.size();
  j["on_road"] = on_road;
  j["tracks"] = waiting.size();
  std::printf("%s\n", j.dump().c_str());
  return kExitOk;
}

}  // namespace

int cmd_gis(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    std::fputs(kUsage, words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  const std::string& verb = words[0];
  if (verb == "import") return cmd_import(words);
  if (verb == "info") return cmd_info(words);
  if (verb == "export") return cmd_export(words);
  if (verb == "render") return cmd_render(words);
  if (verb == "match") return cmd_match(words);
  throw UsageError("unknown verb '" + verb + "' (import, info, export, render, match)");
}

}  // namespace kestrel::cli
