// Replaying a finished run folder (replay.hpp).
#include "replay.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "station_internal.hpp"

namespace kestrel::station {

using nlohmann::json;

namespace {

json parse_json_file(const std::filesystem::path& p) {
  try {
    return json::parse(read_text(p));
  } catch (const json::parse_error& e) {
    throw core::InputError(p.string(), std::string("JSON (") + e.what() + ")");
  }
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i)
    if (i == line.size() || line[i] == ',') {
      out.push_back(line.substr(start, i - start));
      start = i + 1;
    }
  return out;
}

}  // namespace

std::string read_text(const std::filesystem::path& p, const std::string& expected) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw core::InputError(p.string(), expected);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

json parse_telemetry_csv(const std::string& text, const std::string& source) {
  static const char* kColumns[] = {"t", "utc", "lat", "lon", "alt_m", "vn", "ve", "vd", "yaw_deg", "mode", "on_ground"};
  constexpr size_t kN = std::size(kColumns);
  json rows = json::array();
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto f = split(line);
    if (n == 1) {
      bool ok = f.size() == kN;
      for (size_t i = 0; ok && i < kN; ++i) ok = f[i] == kColumns[i];
      if (!ok) throw core::InputError(source, 1, 0, "the header t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground");
      continue;
    }
    if (line.empty()) continue;
    if (f.size() != kN)
      throw core::InputError(source, n, 0, std::to_string(kN) + " comma-separated fields, got " + std::to_string(f.size()));
    auto num = [&](size_t i) {
      double d = 0;
      const auto [p, ec] = std::from_chars(f[i].data(), f[i].data() + f[i].size(), d);
      if (ec != std::errc() || p != f[i].data() + f[i].size() || !std::isfinite(d))
        throw core::InputError(source, n, 0, std::string("a number in column ") + kColumns[i] + ", got '" + std::string(f[i]) + "'");
      return d;
    };
    const double t = num(0), lat = num(2), lon = num(3), alt = num(4), yaw = num(8);
    if (std::abs(lat) > 90 || std::abs(lon) > 180) throw core::InputError(source, n, 0, "lat in [-90, 90] and lon in [-180, 180]");
    if (f[10] != "0" && f[10] != "1") throw core::InputError(source, n, 0, "on_ground 0 or 1, got '" + std::string(f[10]) + "'");
    if (!rows.empty() && t < rows.back()[0].get<double>())
      throw core::InputError(source, n, 0, "times in order (t does not go back)");
    rows.push_back({t, lat, lon, alt, yaw, std::string(f[9]), f[10] == "1"});
  }
  if (n == 0) throw core::InputError(source, 1, 0, "the header t,utc,lat,lon,alt_m,vn,ve,vd,yaw_deg,mode,on_ground");
  return rows;
}

std::string load_replay(const std::filesystem::path& dir) {
  if (!std::filesystem::is_regular_file(dir / "summary.json"))
    throw core::InputError(dir.string(), "a finished run folder of `kestrel mission run --out DIR` (no summary.json)");
  json j;
  j["dir"] = dir.string();
  j["summary"] = parse_json_file(dir / "summary.json");
  for (const char* name : {"paths", "saliency"}) {
    const auto p = dir / (std::string(name) + ".geojson");
    j[name] = std::filesystem::is_regular_file(p) ? parse_json_file(p) : json(nullptr);
  }
  j["uavs"] = json::array();
  for (int i = 0; i < 64; ++i) {
    const auto p = dir / ("telemetry_uav" + std::to_string(i) + ".csv");
    if (!std::filesystem::is_regular_file(p)) break;
    j["uavs"].push_back({{"id", i}, {"samples", parse_telemetry_csv(read_text(p), p.string())}});
  }
  if (j["uavs"].empty()) throw core::InputError(dir.string(), "telemetry_uav0.csv (a search-and-rescue run folder)");
  j["events"] = json::array();
  if (const auto p = dir / "events.jsonl"; std::filesystem::is_regular_file(p)) {
    std::istringstream in(read_text(p));
    int n = 0;
    for (std::string line; std::getline(in, line);) {
      ++n;
      if (line.empty()) continue;
      json e = json::parse(line, nullptr, false);
      if (e.is_discarded() || !e.is_object() || !e.contains("t") || !e["t"].is_number())
        throw core::InputError(p.string(), n, 0, "one JSON object with a number \"t\" per line");
      if (e.contains("event")) e["kind"] = e["event"], e.erase("event");
      e["type"] = "event";
      j["events"].push_back(std::move(e));
    }
  }
  return json_text(j);
}

}  // namespace kestrel::station
