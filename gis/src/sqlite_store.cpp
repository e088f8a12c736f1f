// SQLite store: schema v1 (see docs/GIS.md). Roads keep their WGS84 geometry and junction keys as
// little-endian float64/int64 BLOBs; derived tables (nodes, edges, lanes, crossings, connections)
// are written for SQL users and tools, and the loader rebuilds them from roads plus explicit
// crossings, which is deterministic and as fast as reading them.
#include <signal.h>
#include <sqlite3.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "kestrel/core/atomic_file.hpp"

#include "kestrel/gis/road_network_builder.hpp"
#include "kestrel/gis/store.hpp"

namespace kestrel::gis {

namespace {

class Db {
 public:
  Db(const std::string& path, int flags) : path_(path) {
    if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      db_ = nullptr;
      throw GisError(path + ": cannot open SQLite database: " + msg);
    }
    sqlite3_busy_timeout(db_, 5000);
  }
  ~Db() { sqlite3_close(db_); }
  Db(const Db&) = delete;
  Db& operator=(const Db&) = delete;
  void exec(const std::string& sql) {
    char* err = nullptr;
    if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
      std::string m = err ? err : "?";
      sqlite3_free(err);
      throw GisError(path_ + ": SQLite: " + m);
    }
  }
  sqlite3* get() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  sqlite3* db_ = nullptr;
};

class Stmt {
 public:
  Stmt(Db& db, const char* sql) : db_(db) {
    if (sqlite3_prepare_v2(db.get(), sql, -1, &s_, nullptr) != SQLITE_OK)
      throw GisError(db.path() + ": SQLite: " + sqlite3_errmsg(db.get()) + " in: " + sql);
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& bind(int i, std::int64_t v) { sqlite3_bind_int64(s_, i, v); return *this; }
  Stmt& bind(int i, int v) { sqlite3_bind_int(s_, i, v); return *this; }
  Stmt& bind(int i, std::uint32_t v) { sqlite3_bind_int64(s_, i, v); return *this; }
  Stmt& bind(int i, double v) { sqlite3_bind_double(s_, i, v); return *this; }
  Stmt& bind(int i, const std::string& v) { sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT); return *this; }
  Stmt& bind(int i, std::string_view v) { sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT); return *this; }
  Stmt& blob(int i, const void* p, size_t n) { sqlite3_bind_blob(s_, i, p, static_cast<int>(n), SQLITE_TRANSIENT); return *this; }
  bool step() {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw GisError(db_.path() + ": SQLite: " + sqlite3_errmsg(db_.get()));
  }
  void run() {
    step();
    sqlite3_reset(s_);
    sqlite3_clear_bindings(s_);
  }
  void reset() { sqlite3_reset(s_); sqlite3_clear_bindings(s_); }
  std::int64_t i64(int c) const { return sqlite3_column_int64(s_, c); }
  double f64(int c) const { return sqlite3_column_double(s_, c); }
  std::string text(int c) const {
    auto p = sqlite3_column_text(s_, c);
    return p ? std::string(reinterpret_cast<const char*>(p), static_cast<size_t>(sqlite3_column_bytes(s_, c))) : std::string();
  }
  const void* blob_ptr(int c) const { return sqlite3_column_blob(s_, c); }
  size_t blob_size(int c) const { return static_cast<size_t>(sqlite3_column_bytes(s_, c)); }

 private:
  Db& db_;
  sqlite3_stmt* s_ = nullptr;
};

constexpr const char* kSchema = R"sql(
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE roads(
  idx INTEGER PRIMARY KEY, road_id TEXT NOT NULL UNIQUE, name TEXT NOT NULL, class TEXT NOT NULL,
  lanes_forward INTEGER NOT NULL, lanes_backward INTEGER NOT NULL, oneway INTEGER NOT NULL,
  speed_limit_mps REAL NOT NULL, width_m REAL NOT NULL, roundabout INTEGER NOT NULL, length_m REAL NOT NULL,
  geometry BLOB NOT NULL, node_keys BLOB NOT NULL);
CREATE VIRTUAL TABLE roads_rtree USING rtree(idx, min_lon, max_lon, min_lat, max_lat);
CREATE TABLE nodes(idx INTEGER PRIMARY KEY, node_key INTEGER NOT NULL, lat REAL NOT NULL, lon REAL NOT NULL,
  crossing INTEGER);
CREATE TABLE edges(idx INTEGER PRIMARY KEY, road_idx INTEGER NOT NULL REFERENCES roads(idx),
  from_node INTEGER NOT NULL REFERENCES nodes(idx), to_node INTEGER NOT NULL REFERENCES nodes(idx),
  s_begin_m REAL NOT NULL, s_end_m REAL NOT NULL);
CREATE TABLE lanes(idx INTEGER PRIMARY KEY, road_idx INTEGER NOT NULL REFERENCES roads(idx),
  direction TEXT NOT NULL, lane INTEGER NOT NULL, offset_m REAL NOT NULL, width_m REAL NOT NULL);
CREATE TABLE crossings(idx INTEGER PRIMARY KEY, crossing_id TEXT NOT NULL UNIQUE, explicit INTEGER NOT NULL,
  polygon BLOB NOT NULL);
CREATE VIRTUAL TABLE crossings_rtree USING rtree(idx, min_lon, max_lon, min_lat, max_lat);
CREATE TABLE connections(from_road INTEGER NOT NULL, from_direction TEXT NOT NULL, to_road INTEGER NOT NULL,
  to_direction TEXT NOT NULL, node INTEGER NOT NULL, turn_deg REAL NOT NULL, turn TEXT NOT NULL);
)sql";

std::vector<double> latlon_blob(const std::vector<LatLonAlt>& g) {
  std::vector<double> v;
  v.reserve(2 * g.size());
  for (const auto& p : g) { v.push_back(p.lat_deg); v.push_back(p.lon_deg); }
  return v;
}

std::vector<LatLonAlt> latlon_from(const void* p, size_t n) {
  std::vector<LatLonAlt> g(n / 16);
  const auto* b = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < g.size(); ++i) {
    std::memcpy(&g[i].lat_deg, b + 16 * i, 8);
    std::memcpy(&g[i].lon_deg, b + 16 * i + 8, 8);
  }
  return g;
}

void check_version(Db& db) {
  int has_meta = 0;
  {
    Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'");
    if (s.step()) has_meta = static_cast<int>(s.i64(0));
  }
  if (!has_meta) throw GisError(db.path() + ": not a Kestrel road network store (no meta table)");
  Stmt s(db, "SELECT value FROM meta WHERE key='schema_version'");
  if (!s.step()) throw GisError(db.path() + ": not a Kestrel road network store (no schema_version in meta)");
  const std::string v = s.text(0);
  int version = 0;
  try { version = std::stoi(v); } catch (...) { throw GisError(db.path() + ": schema_version '" + v + "' is not a number"); }
  if (version > kSchemaVersion)
    throw GisError(db.path() + ": road network schema version " + std::to_string(version) +
                   " is newer than this Kestrel supports (" + std::to_string(kSchemaVersion) + "); upgrade Kestrel");
  if (version < kSchemaVersion)
    throw GisError(db.path() + ": road network schema version " + std::to_string(version) +
                   " is older than this Kestrel supports (" + std::to_string(kSchemaVersion) +
                   "); re-import the network from its source with `kestrel gis import`");
}

}  // namespace

namespace {
/// Temporary stores (`<path>.tmp-<pid>-<n>` and their -wal/-shm) left by an import that was killed:
/// removed when their process is gone, so repeated kills do not fill the disk.
void remove_dead_temporaries(const std::string& path) {
  const std::filesystem::path target(path);
  const std::filesystem::path dir = target.has_parent_path() ? target.parent_path() : ".";
  const std::string prefix = target.filename().string() + ".tmp-";
  std::error_code ec;
  std::vector<std::filesystem::path> dead;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + prefix.size(), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) dead.push_back(e.path());
  }
  for (const auto& p : dead) std::filesystem::remove(p, ec);
}
}  // namespace

bool is_kestrel_store(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[16] = {};
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, "SQLite format 3", 16) != 0) return false;
  try {
    Db db(path, SQLITE_OPEN_READONLY);
    Stmt s(db, "SELECT count(*) FROM sqlite_master WHERE type='table' AND name='meta'");
    if (!s.step() || s.i64(0) == 0) return false;
    Stmt v(db, "SELECT count(*) FROM meta WHERE key='schema_version'");
    return v.step() && v.i64(0) > 0;
  } catch (const GisError&) {
    return false;
  }
}

void save_sqlite(const RoadNetwork& net, const std::string& path, const std::string& source) {
  // The new store is built beside the old one and renamed over it when complete: a run killed at
  // any moment leaves the old store (or none) and at most a temporary file, never half a store.
  if (std::filesystem::exists(path) && !is_kestrel_store(path))
    throw GisError(path + ": exists and is not a Kestrel road network store; refusing to overwrite it");
  remove_dead_temporaries(path);
  core::AtomicFile out(path);
  const std::string temp = out.temp_path().string();
  {
  Db db(temp, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  db.exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL;");
  db.exec("BEGIN");
  db.exec(kSchema);
  db.exec("PRAGMA user_version=" + std::to_string(kSchemaVersion));
  {
    Stmt m(db, "INSERT INTO meta(key, value) VALUES(?, ?)");
    m.bind(1, std::string("schema_version")).bind(2, std::to_string(kSchemaVersion)).run();
    m.bind(1, std::string("generator")).bind(2, std::string("kestrel gis")).run();
    m.bind(1, std::string("source")).bind(2, source).run();
    m.bind(1, std::string("origin_lat")).bind(2, std::to_string(net.frame().origin().lat_deg)).run();
    m.bind(1, std::string("origin_lon")).bind(2, std::to_string(net.frame().origin().lon_deg)).run();
  }
  {
    Stmt r(db, "INSERT INTO roads VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?)");
    Stmt t(db, "INSERT INTO roads_rtree VALUES(?,?,?,?,?)");
    auto roads = net.roads();
    auto edges = net.edges();
    auto nodes = net.nodes();
    // Each road's edges, found once (not by a pass over every edge for every road).
    std::vector<std::vector<std::uint32_t>> edges_of(roads.size());
    for (std::uint32_t e = 0; e < edges.size(); ++e) edges_of[edges[e].road].push_back(e);
    for (std::uint32_t i = 0; i < roads.size(); ++i) {
      const Road& road = roads[i];
      auto g = latlon_blob(road.geometry_wgs84);
      // node keys: reconstruct per vertex (junction keys from nodes, others from coordinates)
      std::vector<std::int64_t> keys(road.geometry_wgs84.size());
      for (size_t k = 0; k < keys.size(); ++k) keys[k] = coordinate_key(road.geometry_wgs84[k]);
      for (std::uint32_t ei : edges_of[i]) {
        const auto& e = edges[ei];
        keys[e.first_vertex] = nodes[e.from_node].key;
        keys[e.last_vertex] = nodes[e.to_node].key;
      }
      r.bind(1, i).bind(2, road.id).bind(3, road.name).bind(4, road.road_class).bind(5, road.lanes_forward)
          .bind(6, road.lanes_backward).bind(7, road.oneway() ? 1 : 0).bind(8, road.speed_limit_mps)
          .bind(9, road.width_m).bind(10, road.roundabout ? 1 : 0).bind(11, road.length_m)
          .blob(12, g.data(), g.size() * 8).blob(13, keys.data(), keys.size() * 8);
      r.run();
      double lo0 = 1e9, lo1 = -1e9, la0 = 1e9, la1 = -1e9;
      for (const auto& p : road.geometry_wgs84) {
        lo0 = std::min(lo0, p.lon_deg); lo1 = std::max(lo1, p.lon_deg);
        la0 = std::min(la0, p.lat_deg); la1 = std::max(la1, p.lat_deg);
      }
      t.bind(1, i).bind(2, lo0).bind(3, lo1).bind(4, la0).bind(5, la1).run();
    }
  }
  {
    Stmt s(db, "INSERT INTO nodes VALUES(?,?,?,?,?)");
    auto nodes = net.nodes();
    for (std::uint32_t i = 0; i < nodes.size(); ++i) {
      s.bind(1, i).bind(2, nodes[i].key).bind(3, nodes[i].position.lat_deg).bind(4, nodes[i].position.lon_deg);
      if (nodes[i].crossing >= 0) s.bind(5, nodes[i].crossing);
      s.run();
    }
  }
  {
    Stmt s(db, "INSERT INTO edges VALUES(?,?,?,?,?,?)");
    auto edges = net.edges();
    for (std::uint32_t i = 0; i < edges.size(); ++i)
      s.bind(1, i).bind(2, edges[i].road).bind(3, edges[i].from_node).bind(4, edges[i].to_node)
          .bind(5, edges[i].s_begin_m).bind(6, edges[i].s_end_m).run();
  }
  {
    Stmt s(db, "INSERT INTO lanes VALUES(?,?,?,?,?,?)");
    auto lanes = net.lanes();
    for (std::uint32_t i = 0; i < lanes.size(); ++i)
      s.bind(1, i).bind(2, lanes[i].road).bind(3, to_string(lanes[i].direction)).bind(4, lanes[i].index)
          .bind(5, lanes[i].offset_m).bind(6, lanes[i].width_m).run();
  }
  {
    Stmt s(db, "INSERT INTO crossings VALUES(?,?,?,?)");
    Stmt t(db, "INSERT INTO crossings_rtree VALUES(?,?,?,?,?)");
    auto cs = net.crossings();
    for (std::uint32_t i = 0; i < cs.size(); ++i) {
      auto g = latlon_blob(cs[i].polygon_wgs84);
      s.bind(1, i).bind(2, cs[i].id).bind(3, cs[i].explicit_area ? 1 : 0).blob(4, g.data(), g.size() * 8).run();
      double lo0 = 1e9, lo1 = -1e9, la0 = 1e9, la1 = -1e9;
      for (const auto& p : cs[i].polygon_wgs84) {
        lo0 = std::min(lo0, p.lon_deg); lo1 = std::max(lo1, p.lon_deg);
        la0 = std::min(la0, p.lat_deg); la1 = std::max(la1, p.lat_deg);
      }
      t.bind(1, i).bind(2, lo0).bind(3, lo1).bind(4, la0).bind(5, la1).run();
    }
  }
  {
    Stmt s(db, "INSERT INTO connections VALUES(?,?,?,?,?,?,?)");
    for (const auto& c : net.connections())
      s.bind(1, c.from_road).bind(2, to_string(c.from_direction)).bind(3, c.to_road).bind(4, to_string(c.to_direction))
          .bind(5, c.node).bind(6, c.turn_deg).bind(7, to_string(c.turn)).run();
  }
  db.exec("COMMIT");
  db.exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }  // closed: everything is in the temporary file
  // A leftover -wal/-shm of the old store must not be applied to the new one. The old store was
  // checkpointed when it was written, so its content does not depend on them.
  std::error_code ec;
  for (const char* suffix : {"-wal", "-shm", "-journal"}) std::filesystem::remove(path + suffix, ec);
  try {
    out.commit();
  } catch (const std::runtime_error& e) {
    throw GisError(e.what());
  }
}

RoadNetwork load_sqlite(const std::string& path, ImportReport* report) {
  if (!std::filesystem::exists(path)) throw GisError(path + ": no such file");
  Db db(path, SQLITE_OPEN_READONLY);
  try {
    check_version(db);
  } catch (const GisError&) {
    throw;
  }
  RoadNetworkBuilder b;
  {
    Stmt s(db, "SELECT road_id, name, class, lanes_forward, lanes_backward, speed_limit_mps, width_m, roundabout, "
               "geometry, node_keys FROM roads ORDER BY idx");
    while (s.step()) {
      RawRoad r;
      r.id = s.text(0);
      r.name = s.text(1);
      r.road_class = s.text(2);
      r.lanes_forward = static_cast<int>(s.i64(3));
      r.lanes_backward = static_cast<int>(s.i64(4));
      r.speed_limit_mps = s.f64(5);
      r.width_m = s.f64(6);
      r.roundabout = s.i64(7) != 0;
      r.points = latlon_from(s.blob_ptr(8), s.blob_size(8));
      r.node_keys.resize(s.blob_size(9) / 8);
      if (!r.node_keys.empty()) std::memcpy(r.node_keys.data(), s.blob_ptr(9), r.node_keys.size() * 8);
      b.add_road(std::move(r));
    }
  }
  {
    Stmt s(db, "SELECT crossing_id, polygon FROM crossings WHERE explicit=1 ORDER BY idx");
    while (s.step()) b.add_crossing(RawCrossing{s.text(0), latlon_from(s.blob_ptr(1), s.blob_size(1))});
  }
  ImportReport local;
  RoadNetwork net = std::move(b).build(report ? *report : local);
  return net;
}

struct SqliteRoadQuery::Impl {
  Db db;
  Stmt q;
  explicit Impl(const std::string& path)
      : db(path, SQLITE_OPEN_READONLY),
        q((check_version(db), db), "SELECT r.road_id, r.geometry FROM roads_rtree t JOIN roads r ON r.idx = t.idx "
              "WHERE t.max_lon >= ? AND t.min_lon <= ? AND t.max_lat >= ? AND t.min_lat <= ?") {}
};

SqliteRoadQuery::SqliteRoadQuery(const std::string& path) : impl_(std::make_unique<Impl>(path)) {}
SqliteRoadQuery::~SqliteRoadQuery() = default;

std::vector<std::string> SqliteRoadQuery::roads_near(const LatLonAlt& p, double radius_m) {
  const double dlat = radius_m / 111320.0;
  const double dlon = radius_m / (111320.0 * std::max(0.01, std::cos(p.lat_deg * M_PI / 180)));
  auto& q = impl_->q;
  q.bind(1, p.lon_deg - dlon).bind(2, p.lon_deg + dlon).bind(3, p.lat_deg - dlat).bind(4, p.lat_deg + dlat);
  std::vector<std::pair<double, std::string>> hits;
  const double kx = 111320.0 * std::cos(p.lat_deg * M_PI / 180), ky = 111320.0;
  while (q.step()) {
    auto g = latlon_from(q.blob_ptr(1), q.blob_size(1));
    double best = 1e300;
    for (size_t i = 0; i + 1 < g.size(); ++i) {
      const double ax = (g[i].lon_deg - p.lon_deg) * kx, ay = (g[i].lat_deg - p.lat_deg) * ky;
      const double bx = (g[i + 1].lon_deg - p.lon_deg) * kx, by = (g[i + 1].lat_deg - p.lat_deg) * ky;
      const double dx = bx - ax, dy = by - ay, l2 = dx * dx + dy * dy;
      double t = l2 > 0 ? -(ax * dx + ay * dy) / l2 : 0;
      t = std::clamp(t, 0.0, 1.0);
      const double px = ax + t * dx, py = ay + t * dy;
      best = std::min(best, px * px + py * py);
    }
    if (best <= radius_m * radius_m) hits.emplace_back(best, q.text(0));
  }
  q.reset();
  std::sort(hits.begin(), hits.end());
  std::vector<std::string> out;
  for (auto& h : hits) out.push_back(std::move(h.second));
  return out;
}

}  // namespace kestrel::gis
