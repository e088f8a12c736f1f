// The GIS feed of the traffic pipeline (GisMatchFeed): raw positions through the online map matcher.
#include "kestrel/traffic/gis_feed.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "kestrel/gis/import.hpp"

namespace kestrel::traffic {
namespace {

gis::RoadNetwork straight_road() {
  const char* text = R"({"type":"FeatureCollection","features":[
    {"type":"Feature","properties":{"id":"main","lanes":2},
     "geometry":{"type":"LineString","coordinates":[[15.6,58.4],[15.61,58.4]]}}]})";
  gis::ImportReport rep;
  gis::RoadNetworkBuilder b;
  gis::read_geojson_text(text, "main.geojson", b, rep);
  return std::move(b).build(rep);
}

// A 1 Hz track is silent for a second between two fixes, while other tracks report: it is not a lost
// track to be flushed then, or every fix would be decided alone, without the matcher's look-ahead.
TEST(GisMatchFeed, OneHertzTracksKeepTheMatchersLookAhead) {
  const gis::RoadNetwork net = straight_road();
  SymbolTable sym;
  GisMatchFeed feed(net, sym);
  const Symbol car = sym.intern("car"), other = sym.intern("other");
  const gis::Enu a = net.to_local({58.4, 15.6, 0});
  std::vector<RoadPosition> out;
  std::size_t most_pending = 0;
  for (int k = 0; k < 30; ++k) {
    auto ll = net.to_wgs84({a.e_m + 20 + 10.0 * k, a.n_m - 1.8, 0});
    feed.push(k, car, ll.lat_deg, ll.lon_deg, out);
    ll = net.to_wgs84({a.e_m + 600 - 10.0 * k, a.n_m + 1.8, 0});
    feed.push(k + 0.7, other, ll.lat_deg, ll.lon_deg, out);
    most_pending = std::max(most_pending, feed.pending());
  }
  EXPECT_GE(most_pending, 20u);  // the matcher's 12-fix lag on each track, not one fix
  feed.flush(out);
  ASSERT_EQ(out.size(), 60u);
  for (const auto& p : out) {
    EXPECT_EQ(sym.text(p.road), "main");
    EXPECT_EQ(p.direction, p.track == car ? TravelDirection::kForward : TravelDirection::kBackward);
  }
  // a track that stops reporting is still flushed after a few of its intervals
  GisMatchFeed lost(net, sym);
  std::vector<RoadPosition> out2;
  for (int k = 0; k < 10; ++k) {
    const auto ll = net.to_wgs84({a.e_m + 20 + 10.0 * k, a.n_m - 1.8, 0});
    lost.push(k, car, ll.lat_deg, ll.lon_deg, out2);
  }
  for (int k = 10; k < 20; ++k) {
    const auto ll = net.to_wgs84({a.e_m + 20 + 10.0 * k, a.n_m + 1.8, 0});
    lost.push(k, other, ll.lat_deg, ll.lon_deg, out2);
  }
  std::size_t of_car = 0;
  for (const auto& p : out2) of_car += p.track == car;
  EXPECT_EQ(of_car, 10u);
}

}  // namespace
}  // namespace kestrel::traffic
