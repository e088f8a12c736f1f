// libFuzzer target: arbitrary bytes as a tracks CSV and as a matched CSV — the one reader of each that
// `gis match` and `traffic` share. core::InputError is the expected outcome for bad input; each input is
// also read with small line and column limits (64 bytes, 8 columns) so the fuzzer reaches the limits'
// checks within its input size, and with skip_bad_rows. Rows that parse are formatted back as matched
// rows, and are map-matched on a small network (a T-junction and a one-way loop): once as given (mostly
// far away, so off-road) and once with lat/lon read as metres around the network, so that arbitrary
// time sequences (gaps, bursts at any rate) run through the matcher's grouping, lag, chains, outliers,
// smoothing and bias estimate.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "kestrel/gis/import.hpp"
#include "kestrel/gis/map_matching.hpp"
#include "kestrel/gis/road_network_builder.hpp"
#include "kestrel/gis/tracks_csv.hpp"

namespace {

const kestrel::gis::RoadNetwork& network() {
  using namespace kestrel::gis;
  static const RoadNetwork net = [] {
    const char* text = R"({"type":"FeatureCollection","features":[
      {"type":"Feature","properties":{"id":"main","lanes":2,"width_m":7},
       "geometry":{"type":"LineString","coordinates":[[15.600,58.400],[15.602,58.400],[15.604,58.400]]}},
      {"type":"Feature","properties":{"id":"side","lanes":1,"oneway":true},
       "geometry":{"type":"LineString","coordinates":[[15.602,58.400],[15.602,58.402]]}},
      {"type":"Feature","properties":{"id":"loop","lanes":1,"oneway":true},
       "geometry":{"type":"LineString","coordinates":[[15.604,58.400],[15.605,58.401],[15.604,58.402],[15.604,58.400]]}}]})";
    ImportReport rep;
    RoadNetworkBuilder b;
    read_geojson_text(text, "fuzz.geojson", b, rep);
    return std::move(b).build(rep);
  }();
  return net;
}

}  // namespace

// The readers under both policies and small limits; returns nothing (only crashes and leaks matter).
static void read_with_limits(std::string_view text) {
  using namespace kestrel::gis;
  for (bool skip : {false, true}) {
    for (std::size_t line_bytes : {std::size_t{64}, std::size_t{1} << 16}) {
      CsvReadOptions o;
      o.skip_bad_rows = skip;
      o.max_line_bytes = line_bytes;
      o.max_columns = line_bytes == 64 ? 8 : 256;
      try {
        auto r = parse_track_rows(text, "fuzz.csv", o);
        for (const auto& e : r.skipped) (void)e.what();
      } catch (const kestrel::core::InputError&) {
      }
      try {
        (void)parse_matched_rows(text, "fuzz.csv", o);
      } catch (const kestrel::core::InputError&) {
      }
    }
  }
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
  read_with_limits(std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    auto obs = parse_tracks_csv(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.csv");
    for (const auto& o : obs) {
      MatchResult m;
      m.t_s = o.t_s;
      m.track_id = o.track_id;
      (void)format_matched_row(m);
    }
    const RoadNetwork& net = network();
    OnlineMatcher as_given(net), near(net);
    std::vector<MatchResult> out;
    const Enu origin = net.to_local({58.4, 15.6, 0});
    for (const auto& o : obs) {
      as_given.push(o, out);
      Observation q = o;
      const auto ll = net.to_wgs84({origin.e_m + std::fmod(o.lon_deg, 400.0), origin.n_m + std::fmod(o.lat_deg, 300.0), 0});
      q.lat_deg = ll.lat_deg;
      q.lon_deg = ll.lon_deg;
      near.push(q, out);
      for (const auto& r : out) (void)format_matched_row(r);
      out.clear();
    }
    as_given.flush(out);
    near.flush(out);
    for (const auto& r : out) (void)format_matched_row(r);
  } catch (const kestrel::core::InputError&) {
  }
  return 0;
}
