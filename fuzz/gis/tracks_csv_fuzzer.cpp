// libFuzzer target: arbitrary bytes as a tracks CSV. GisError is the expected outcome for bad
// input; rows that parse are formatted back as matched rows, and are map-matched on a small
// network (a T-junction and a one-way loop): once as given (mostly far away, so off-road) and once
// with lat/lon read as metres around the network, so that arbitrary time sequences (repeats, going
// backwards, NaN, bursts at any rate) run through the matcher's grouping, lag, chains, outliers,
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

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace kestrel::gis;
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
  } catch (const GisError&) {
  }
  return 0;
}
