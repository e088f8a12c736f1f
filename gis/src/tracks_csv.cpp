// Tracks CSV reader and matched CSV writer (see tracks_csv.hpp).
#include "kestrel/gis/tracks_csv.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace kestrel::gis {

namespace {

// Splits one CSV record starting at `pos`; advances pos past the record's line end. Quoted fields
// may contain commas, doubled quotes and newlines (counted into `line`).
bool next_record(std::string_view text, size_t& pos, std::vector<std::string>& fields, size_t& line,
                 const std::string& source) {
  fields.clear();
  if (pos >= text.size()) return false;
  std::string cur;
  bool quoted = false, was_quoted = false;
  const size_t start_line = line;
  while (pos < text.size()) {
    char c = text[pos++];
    if (quoted) {
      if (c == '"') {
        if (pos < text.size() && text[pos] == '"') { cur.push_back('"'); ++pos; }
        else quoted = false;
      } else {
        if (c == '\n') ++line;
        cur.push_back(c);
      }
      continue;
    }
    if (c == '"' && cur.empty() && !was_quoted) { quoted = true; was_quoted = true; continue; }
    if (c == ',') { fields.push_back(std::move(cur)); cur.clear(); was_quoted = false; continue; }
    if (c == '\r') continue;
    if (c == '\n') { ++line; break; }
    cur.push_back(c);
  }
  if (quoted) throw GisError(source + ":" + std::to_string(start_line) + ": unterminated quoted field");
  fields.push_back(std::move(cur));
  return true;
}

std::string trim(std::string s) {
  auto ns = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), ns));
  s.erase(std::find_if(s.rbegin(), s.rend(), ns).base(), s.end());
  return s;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

std::vector<Observation> parse_tracks_csv(std::string_view text, const std::string& source) {
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF && static_cast<unsigned char>(text[1]) == 0xBB &&
      static_cast<unsigned char>(text[2]) == 0xBF)
    text.remove_prefix(3);
  size_t pos = 0, line = 1;
  std::vector<std::string> f;
  // header: first non-empty record
  size_t header_line = line;
  do {
    header_line = line;
    if (!next_record(text, pos, f, line, source)) throw GisError(source + ": empty file, expected a header row t,track_id,lat,lon");
  } while (f.size() == 1 && trim(f[0]).empty());
  int ct = -1, cid = -1, clat = -1, clon = -1;
  for (size_t i = 0; i < f.size(); ++i) {
    const std::string h = lower(trim(f[i]));
    if (h == "t" || h == "t_s") ct = static_cast<int>(i);
    else if (h == "track_id" || h == "id") cid = static_cast<int>(i);
    else if (h == "lat" || h == "lat_deg" || h == "latitude") clat = static_cast<int>(i);
    else if (h == "lon" || h == "lon_deg" || h == "longitude") clon = static_cast<int>(i);
  }
  auto need = [&](int c, const char* name) {
    if (c < 0) throw GisError(source + ":" + std::to_string(header_line) + ": header has no column '" + name +
                              "' (expected at least t,track_id,lat,lon)");
  };
  need(ct, "t"); need(cid, "track_id"); need(clat, "lat"); need(clon, "lon");
  const size_t ncols = f.size();
  std::vector<Observation> out;
  while (true) {
    const size_t rec_line = line;
    if (!next_record(text, pos, f, line, source)) break;
    if (f.size() == 1 && trim(f[0]).empty()) continue;
    if (f.size() != ncols)
      throw GisError(source + ":" + std::to_string(rec_line) + ": expected " + std::to_string(ncols) + " fields, got " +
                     std::to_string(f.size()));
    auto num = [&](int c, const char* name) {
      const std::string v = trim(f[static_cast<size_t>(c)]);
      double d = 0;
      auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
      if (v.empty() || ec != std::errc() || p != v.data() + v.size() || !std::isfinite(d))
        throw GisError(source + ":" + std::to_string(rec_line) + ": column " + name + ": expected a finite number, got '" +
                       v.substr(0, 40) + "'");
      return d;
    };
    Observation o;
    o.t_s = num(ct, "t");
    o.track_id = trim(f[static_cast<size_t>(cid)]);
    o.lat_deg = num(clat, "lat");
    o.lon_deg = num(clon, "lon");
    if (o.lat_deg < -90 || o.lat_deg > 90)
      throw GisError(source + ":" + std::to_string(rec_line) + ": column lat: out of range [-90, 90]");
    if (o.lon_deg < -180 || o.lon_deg > 180)
      throw GisError(source + ":" + std::to_string(rec_line) + ": column lon: out of range [-180, 180]");
    out.push_back(std::move(o));
  }
  return out;
}

std::vector<Observation> read_tracks_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw GisError(path + ": cannot open");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_tracks_csv(ss.str(), path);
}

std::string_view matched_csv_header() { return "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p"; }

std::string format_matched_row(const MatchResult& m) {
  auto quote = [](const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) { if (c == '"') q += '"'; q += c; }
    return q + "\"";
  };
  char buf[160];
  std::string row;
  std::snprintf(buf, sizeof buf, "%.3f,", m.t_s);
  row += buf;
  row += quote(m.track_id);
  row += ',';
  row += quote(m.road_id);
  if (m.on_road()) {
    std::snprintf(buf, sizeof buf, ",%s,%.2f,%.2f,%d,%d,%.4f", std::string(to_string(m.direction)).c_str(), m.s_m,
                  m.offset_m, m.lane, m.in_crossing ? 1 : 0, m.p);
  } else {
    std::snprintf(buf, sizeof buf, ",,,,,%d,0", m.in_crossing ? 1 : 0);
  }
  row += buf;
  return row;
}

}  // namespace kestrel::gis
