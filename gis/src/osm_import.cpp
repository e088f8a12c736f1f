// OpenStreetMap import through libosmium: one pass over nodes and ways with a location index,
// `highway=*` vehicle ways become raw roads with OSM node ids as junction keys and the usual
// defaults for missing tags (road_defaults.hpp).
#include <osmium/handler.hpp>
#include <osmium/handler/node_locations_for_ways.hpp>
#include <osmium/index/map/flex_mem.hpp>
#include <osmium/io/any_input.hpp>
#include <osmium/visitor.hpp>

#include <cmath>
#include <string>

#include "kestrel/gis/import.hpp"
#include "road_defaults.hpp"

namespace kestrel::gis {

bool is_vehicle_highway(std::string_view h) {
  static constexpr std::string_view kKinds[] = {
      "motorway", "trunk", "primary", "secondary", "tertiary", "unclassified", "residential",
      "motorway_link", "trunk_link", "primary_link", "secondary_link", "tertiary_link",
      "living_street", "service", "road", "track", "busway"};
  for (auto k : kKinds)
    if (h == k) return true;
  return false;
}

namespace {

namespace d = defaults;

class RoadHandler : public osmium::handler::Handler {
 public:
  RoadHandler(RoadNetworkBuilder& b, ImportReport& r) : builder_(b), report_(r) {}

  void way(const osmium::Way& way) {
    const char* hw = way.tags()["highway"];
    if (!hw || !is_vehicle_highway(hw)) return;
    const char* area = way.tags()["area"];
    if (area && std::string_view(area) == "yes") return;
    const std::string id = std::to_string(way.id());
    RawRoad r;
    r.id = id;
    r.road_class = hw;
    if (const char* n = way.tags()["name"]) r.name = n;
    else if (const char* ref = way.tags()["ref"]) r.name = ref;
    const char* junction = way.tags()["junction"];
    r.roundabout = junction && (std::string_view(junction) == "roundabout" || std::string_view(junction) == "circular");

    // one-way: +1 along the way, -1 against it, 0 both
    int oneway = d::implied_oneway(r.road_class, r.roundabout) ? 1 : 0;
    if (const char* ow = way.tags()["oneway"]) {
      std::string_view v = ow;
      if (v == "yes" || v == "true" || v == "1") oneway = 1;
      else if (v == "-1" || v == "reverse") oneway = -1;
      else if (v == "no" || v == "false" || v == "0") oneway = 0;
      else if (v != "reversible" && v != "alternating") report_.warn("way " + id + ": oneway=" + std::string(v) + " not understood, taken as two-way");
    }
    auto tag_int = [&](const char* key) -> std::optional<int> {
      const char* v = way.tags()[key];
      if (!v) return std::nullopt;
      auto n = d::parse_int(v);
      if (!n || *n < 0 || *n > 16) {
        report_.warn("way " + id + ": " + key + "=" + v + " not understood, default used");
        return std::nullopt;
      }
      return n;
    };
    auto lanes = tag_int("lanes");
    auto lf = tag_int("lanes:forward");
    auto lb = tag_int("lanes:backward");
    if (oneway != 0) {
      int n = lanes.value_or(lf.value_or(lb.value_or(d::lanes_per_direction(r.road_class, true))));
      if (n <= 0) n = 1;
      r.lanes_forward = oneway > 0 ? n : 0;
      r.lanes_backward = oneway > 0 ? 0 : n;
    } else if (lf && lb) {
      r.lanes_forward = *lf;
      r.lanes_backward = *lb;
    } else if (lanes && (lf || lb)) {
      r.lanes_forward = lf ? *lf : std::max(1, *lanes - *lb);
      r.lanes_backward = lb ? *lb : std::max(1, *lanes - *lf);
    } else if (lanes && *lanes >= 2) {
      r.lanes_forward = *lanes - *lanes / 2;
      r.lanes_backward = *lanes / 2;
    } else {
      r.lanes_forward = r.lanes_backward = d::lanes_per_direction(r.road_class, false);
    }
    if (r.lanes_forward + r.lanes_backward == 0) r.lanes_forward = r.lanes_backward = 1;
    double speed = d::speed_kmh(r.road_class);
    if (const char* ms = way.tags()["maxspeed"]) {
      if (auto v = d::parse_maxspeed_kmh(ms)) speed = *v;
      else report_.warn("way " + id + ": maxspeed=" + ms + " not understood, default used");
    }
    r.speed_limit_mps = speed / 3.6;
    const int total_lanes = lanes.value_or(r.lanes_forward + r.lanes_backward);
    r.width_m = std::max(1, total_lanes) * d::lane_width_m(r.road_class);
    if (const char* w = way.tags()["width"]) {
      if (auto v = d::parse_width_m(w)) r.width_m = *v;
      else report_.warn("way " + id + ": width=" + w + " not understood, default used");
    }
    size_t missing = 0;
    for (const auto& nr : way.nodes()) {
      const auto& loc = nr.location();
      if (!loc.valid()) {
        ++missing;
        continue;
      }
      r.points.push_back({loc.lat(), loc.lon(), 0});
      r.node_keys.push_back(nr.ref());
    }
    if (r.points.size() < 2) {
      report_.warn("way " + id + ": fewer than two usable nodes (" + std::to_string(way.nodes().size()) + " listed, " +
                   std::to_string(missing) + " missing or invalid), skipped");
      ++report_.skipped;
      return;
    }
    if (missing > 0)
      report_.warn("way " + id + ": " + std::to_string(missing) + " of " + std::to_string(way.nodes().size()) +
                   " nodes missing or invalid, imported without them");
    builder_.add_road(std::move(r));
  }

 private:
  RoadNetworkBuilder& builder_;
  ImportReport& report_;
};

}  // namespace

namespace {
/// Runs `read` (which opens the file) with libosmium's errors turned into GisError naming `path`.
template <class Read>
void with_osm_errors(const std::string& path, const Read& read) {
  try {
    read();
  } catch (const osmium::xml_error& e) {
    throw GisError(path + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) +
                   ": malformed OSM XML: " + e.error_string);
  } catch (const osmium::pbf_error& e) {
    throw GisError(path + ": malformed OSM PBF: " + e.what());
  } catch (const osmium::format_version_error& e) {
    throw GisError(path + ": unsupported OSM format version: " + e.what());
  } catch (const std::system_error& e) {
    throw GisError(path + ": cannot read: " + e.what());
  } catch (const GisError&) {
    throw;
  } catch (const std::exception& e) {
    throw GisError(path + ": cannot read OSM data: " + e.what());
  }
}
}  // namespace

void read_osm(const std::string& path, RoadNetworkBuilder& builder, ImportReport& report) {
  using Index = osmium::index::map::FlexMem<osmium::unsigned_object_id_type, osmium::Location>;
  with_osm_errors(path, [&] {
    osmium::io::File file(path);
    osmium::io::Reader reader(file, osmium::osm_entity_bits::node | osmium::osm_entity_bits::way);
    Index index;
    osmium::handler::NodeLocationsForWays<Index> locations(index);
    locations.ignore_errors();
    RoadHandler handler(builder, report);
    osmium::apply(reader, locations, handler);
    reader.close();
  });
}

std::optional<OsmWay> read_osm_way(const std::string& path, std::int64_t way_id) {
  std::optional<OsmWay> out;
  std::vector<std::int64_t> refs;
  with_osm_errors(path, [&] {
    {
      osmium::io::Reader reader(osmium::io::File(path), osmium::osm_entity_bits::way);
      while (osmium::memory::Buffer buffer = reader.read()) {
        for (const auto& way : buffer.select<osmium::Way>()) {
          if (way.id() != way_id) continue;
          out.emplace();
          out->id = way_id;
          for (const auto& tag : way.tags()) out->tags[tag.key()] = tag.value();
          for (const auto& nr : way.nodes()) refs.push_back(nr.ref());
        }
      }
      reader.close();
    }
    if (!out) return;
    std::map<std::int64_t, osmium::Location> where;
    for (auto r : refs) where[r] = osmium::Location();
    osmium::io::Reader reader(osmium::io::File(path), osmium::osm_entity_bits::node);
    while (osmium::memory::Buffer buffer = reader.read())
      for (const auto& node : buffer.select<osmium::Node>())
        if (auto it = where.find(node.id()); it != where.end()) it->second = node.location();
    reader.close();
    for (auto r : refs) {
      const auto& loc = where[r];
      if (!loc.valid()) {
        ++out->missing_nodes;
        continue;
      }
      out->nodes.push_back({loc.lat(), loc.lon(), 0});
    }
  });
  return out;
}

}  // namespace kestrel::gis
