// The station's requests and state (station.hpp): who may command, the viewers, /api/state, the
// snapshot a new viewer gets, planning an area and starting the flight.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <sstream>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/gis/geodesy.hpp"
#include "bus.hpp"
#include "station_internal.hpp"

namespace kestrel::station {

using nlohmann::json;

json latlon_array(const std::vector<gis::LatLonAlt>& ps) {
  json a = json::array();
  for (const auto& p : ps) a.push_back({p.lat_deg, p.lon_deg});
  return a;
}

json parse_request(const std::string& body) {
  if (body.empty()) return json::object();
  json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) throw core::InputError("request", "a JSON object (the body does not parse as JSON)");
  if (!j.is_object()) throw core::InputError("request", "a JSON object, got " + std::string(j.type_name()));
  return j;
}

tasks::Area request_area(const json& r) {
  if (r.contains("area") && r.contains("file")) throw core::InputError("request", "either \"area\" or \"file\", not both");
  tasks::Area a;
  if (r.contains("area")) {
    const auto& v = r["area"];
    if (!v.is_array() || v.size() < 3 || v.size() > 10000)
      throw core::InputError("request.area", "an array of 3 to 10000 [lat, lon] vertices");
    for (size_t i = 0; i < v.size(); ++i) {
      const auto& p = v[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
        throw core::InputError("request.area[" + std::to_string(i) + "]", "[lat, lon] in degrees");
      a.vertices.push_back(gis::LatLonAlt{p[0].get<double>(), p[1].get<double>(), 0});
    }
    if (a.vertices.size() > 3 && a.vertices.front().lat_deg == a.vertices.back().lat_deg &&
        a.vertices.front().lon_deg == a.vertices.back().lon_deg)
      a.vertices.pop_back();  // a closed ring
    a.source = "the station's area (" + std::to_string(a.vertices.size()) + " vertices)";
    tasks::validate_area(a);
    return a;
  }
  if (r.contains("file")) {
    const auto& f = r["file"];
    if (!f.is_object() || !f.contains("name") || !f.contains("text") || !f["name"].is_string() || !f["text"].is_string())
      throw core::InputError("request.file", "{\"name\": FILE.plan|FILE.geojson, \"text\": its content}");
    const auto name = f["name"].get<std::string>();
    auto ext = std::filesystem::path(name).extension().string();
    for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (ext != ".plan" && ext != ".geojson" && ext != ".json")
      throw core::InputError("request.file.name", "a .plan or .geojson file, got '" + name + "'");
    // tasks::load_area_file reads files: the text goes through a private temporary one.
    static std::atomic<unsigned> counter{0};
    const auto tmp = std::filesystem::temp_directory_path() /
                     ("kestrel-station-" + std::to_string(getpid()) + "-" + std::to_string(counter++) + ext);
    core::write_file_atomic(tmp, f["text"].get<std::string>());
    try {
      a = tasks::load_area_file(tmp);
    } catch (const core::InputError& e) {
      std::filesystem::remove(tmp);
      std::string msg = e.what();
      for (auto at = msg.find(tmp.string()); at != std::string::npos; at = msg.find(tmp.string()))
        msg.replace(at, tmp.string().size(), name);  // name the user's file, not ours
      throw core::InputError("request.file", msg);
    }
    std::filesystem::remove(tmp);
    a.source = name;
    tasks::validate_area(a);
    return a;
  }
  return tasks::default_area();
}

tasks::SarConfig sar_config(const StationConfig& cfg, const tasks::Area& area) {
  tasks::SarConfig c;
  c.mission.chart = cfg.chart;
  c.model_dir = cfg.model_dir;
  c.scene = tasks::default_sar_scene();
  c.mission.area = area;
  c.uavs = 2;
  tasks::validate_sar(c);
  return c;
}

json plan_of(const tasks::SarConfig& c) {
  const gis::LocalFrame scene(c.scene.origin);
  auto geo = [&](const std::vector<Eigen::Vector2d>& en) {
    json a = json::array();
    for (const auto& p : en) {
      const auto g = scene.to_geodetic(gis::Enu{p.x(), p.y(), 0});
      a.push_back({g.lat_deg, g.lon_deg});
    }
    return a;
  };
  json j;
  j["area"] = latlon_array(c.mission.area.vertices);
  j["source"] = c.mission.area.source;
  j["uavs"] = json::array();
  for (const auto& u : tasks::plan_sar(c))
    j["uavs"].push_back({{"id", u.id}, {"alt_m", u.scan_alt_m}, {"speed_mps", u.speed_mps}, {"swath_m", u.swath_m},
                         {"spacing_m", u.line_spacing_m}, {"part", geo(u.part_en)}, {"path", geo(u.flight.scan_path_en)}});
  j["pads"] = json::array();
  for (const auto& p : c.scene.pads) j["pads"].push_back({{"uav", p.uav}, {"lat", p.lat_deg}, {"lon", p.lon_deg}});
  return j;
}

Station::Station(StationConfig config) : cfg_(std::move(config)), live_(std::make_unique<Live>()) {
  if (cfg_.run_dir) replay_ = load_replay(*cfg_.run_dir);
  if (cfg_.roads) {
    roads_ = read_text(*cfg_.roads);
    const json j = json::parse(roads_, nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("type"))
      throw core::InputError(cfg_.roads->string(), "a GeoJSON object (FeatureCollection of roads)");
  }
  if (!cfg_.wall_ms || !cfg_.steady_s || !cfg_.sleep_s) throw std::invalid_argument("station: clocks not injected");
  if (!cfg_.mqtt.empty()) bus_ = std::make_unique<Bus>(*this, cfg_);
}

Station::~Station() {
  bus_.reset();  // no bus callback runs after this
  stop_ = true;
  if (flight_.joinable()) flight_.join();
}

bool Station::authorised(const std::string& token) const {
  if (cfg_.token.empty() || token.size() != cfg_.token.size()) return false;
  unsigned char diff = 0;  // constant time over the token's length
  for (size_t i = 0; i < token.size(); ++i) diff |= static_cast<unsigned char>(token[i] ^ cfg_.token[i]);
  return diff == 0;
}

void Station::attach(const std::shared_ptr<Viewer>& v) {
  std::lock_guard lock(viewers_m_);
  viewers_.insert(v);
}

void Station::detach(const std::shared_ptr<Viewer>& v) {
  std::lock_guard lock(viewers_m_);
  viewers_.erase(v);
}

void Station::detach_all() {
  std::lock_guard lock(viewers_m_);
  viewers_.clear();
}

std::size_t Station::viewers() const {
  std::lock_guard lock(viewers_m_);
  return viewers_.size();
}

namespace {
constexpr std::size_t kMaxPending = 16384;  // an I/O thread this far behind loses old telemetry first
}

void Station::publish(const Text& m, bool telemetry) {
  std::function<void()> wake;
  {
    std::lock_guard lock(pending_m_);
    if (pending_.size() >= kMaxPending) {
      auto t = std::find_if(pending_.begin(), pending_.end(), [](const Pending& p) { return p.telemetry; });
      pending_.erase(t == pending_.end() ? pending_.begin() : t);
    }
    pending_.push_back({m, telemetry});
    if (waker_ && !fan_pending_.exchange(true)) wake = waker_;
  }
  ++published_;
  if (wake) {
    wake();
  } else if (!fan_pending_.load()) {
    fan_out();
  }
}

void Station::set_fan_out_waker(std::function<void()> wake) {
  std::lock_guard lock(pending_m_);
  waker_ = std::move(wake);
  fan_pending_ = false;
}

void Station::fan_out() {
  std::vector<Pending> batch;
  {
    std::lock_guard lock(pending_m_);
    fan_pending_ = false;
    batch.swap(pending_);
  }
  std::vector<std::shared_ptr<Viewer>> over;
  {
    std::lock_guard lock(viewers_m_);
    for (const auto& v : viewers_) {
      bool ok = true;
      for (const auto& p : batch) ok = v->outbox.push(p.text, p.telemetry) && ok;
      if (!ok) over.push_back(v);
      if (!batch.empty()) v->wake();
    }
  }
  for (const auto& v : over) v->overflow();
}

json Station::state(bool snapshot) const {
  json j;
  {
    std::lock_guard lock(live_m_);
    j["uavs"] = json::array();
    for (const auto& u : live_->uavs) {
      json e = u.last.is_null() ? json::object() : u.last;
      e["failsafes"] = u.failsafes;
      j["uavs"].push_back(e);
    }
    j["events"] = live_->events;
    j["bodies"] = json::array();
    for (const auto& [id, b] : live_->bodies.items()) j["bodies"].push_back(b);
    j["running"] = running_.load();
    j["run"] = live_->run;
    j["t"] = live_->t_s;
    j["coverage"] = live_->coverage;
    j["replay"] = !replay_.empty();
    j["result"] = live_->result;
    if (snapshot) {
      j["type"] = "snapshot";
      j["plan"] = live_->plan;
      j["trails"] = json::array();
      for (const auto& u : live_->uavs) j["trails"].push_back(u.trail);
      j["roads"] = !roads_.empty();
    }
  }
  j["fleet"] = nullptr;
  if (bus_) bus_->add_to(j, snapshot);  // after the flight's: their lock is not held meanwhile
  return j;
}

std::string Station::state_json() const { return json_text(state(false)); }

std::string Station::snapshot_message() const { return json_text(state(true)); }

std::string Station::plan_json(const std::string& request) const {
  const json r = parse_request(request);
  return json_text(plan_of(sar_config(cfg_, request_area(r))));
}

std::string Station::start_mission(const std::string& request) {
  const json r = parse_request(request);
  auto c = std::make_shared<tasks::SarConfig>(sar_config(cfg_, request_area(r)));
  if (r.contains("speed") && (!r["speed"].is_number() || r["speed"].get<double>() < 0 || r["speed"].get<double>() > 1e6))
    throw core::InputError("request.speed", "simulated seconds per wall second, 0 (as fast as possible) to 1e6");
  const double speed = r.contains("speed") ? r["speed"].get<double>() : cfg_.speed;
  json plan = plan_of(*c);
  bool expected = false;
  if (!running_.compare_exchange_strong(expected, true)) throw BusyError("a mission is flying; wait for it to land");
  if (flight_.joinable()) flight_.join();  // the previous run, finished
  const int run = ++runs_;
  {
    std::lock_guard lock(live_m_);
    *live_ = Live{};
    live_->run = run;
    live_->plan = plan;
    live_->uavs.resize(c->uavs);
  }
  publish(std::make_shared<const std::string>(json_text(json{{"type", "plan"}, {"run", run}, {"plan", plan}})), false);
  auto holder = std::make_shared<std::pair<tasks::SarConfig, double>>(std::move(*c), speed);
  flight_ = std::thread([this, run, holder] { fly(run, holder); });
  return json_text(json{{"run", run}, {"uavs", holder->first.uavs}, {"speed", speed}});
}

void Station::wait() {
  while (running_.load()) cfg_.sleep_s(0.01);
}

}  // namespace kestrel::station
