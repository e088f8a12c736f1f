// CSV readers with per-row diagnostics (csv_input.hpp).
#include "kestrel/reasoning/csv_input.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace kestrel::reasoning {
namespace {

// Splits one CSV record (RFC 4180 quotes; no embedded newlines). False on an unterminated quote.
bool split(std::string_view line, std::vector<std::string>& out) {
  out.clear();
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(std::move(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (quoted) return false;
  out.push_back(std::move(cur));
  return true;
}

std::string trim(std::string s) {
  auto b = s.find_first_not_of(" \t\r");
  auto e = s.find_last_not_of(" \t\r");
  return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}

std::optional<double> number(const std::string& s) {
  double d = 0;
  auto t = trim(s);
  if (t.empty()) return std::nullopt;
  auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
  if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(d)) return std::nullopt;
  return d;
}

struct Reader {
  std::string_view text;
  const std::string& source;
  bool strict;
  std::vector<CsvIssue>* issues;
  std::map<std::string, std::size_t> columns;
  std::size_t width = 0;
  int line_no = 0;
  std::size_t pos = 0;

  bool next(std::string_view& line) {
    while (pos < text.size()) {
      auto e = text.find('\n', pos);
      if (e == std::string_view::npos) e = text.size();
      line = text.substr(pos, e - pos);
      pos = e + 1;
      ++line_no;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line.find_first_not_of(" \t") == std::string_view::npos) continue;
      return true;
    }
    return false;
  }
  [[noreturn]] void fatal(int line, const std::string& what) const {
    throw CsvError(source + ":" + std::to_string(line) + ": " + what);
  }
  void header(const std::vector<std::string>& required) {
    std::string_view line;
    if (!next(line)) fatal(1, "empty file: expected a header row with " + join(required));
    std::vector<std::string> f;
    if (!split(line, f)) fatal(line_no, "unterminated quote in the header row");
    for (std::size_t i = 0; i < f.size(); ++i) columns[trim(f[i])] = i;
    width = f.size();
    for (const auto& r : required)
      if (!columns.count(r)) fatal(line_no, "header row lacks column '" + r + "' (needs " + join(required) + ")");
  }
  static std::string join(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
    return s;
  }
  std::optional<std::size_t> col(const std::string& name) const {
    auto it = columns.find(name);
    if (it == columns.end()) return std::nullopt;
    return it->second;
  }
  /// Records a bad row; throws in strict mode.
  void bad(const std::string& what) {
    if (strict) fatal(line_no, what);
    issues->push_back({line_no, what});
  }
};

// Shared checks on (track, t): backwards in time and duplicates.
struct OrderCheck {
  std::unordered_map<std::string, double> last;
  std::optional<std::string> check(const std::string& track, double t) {
    auto it = last.find(track);
    if (it != last.end()) {
      if (t == it->second) return "duplicate row for track '" + track + "' at t=" + fmt(t);
      if (t < it->second)
        return "time goes backwards within track '" + track + "' (t=" + fmt(t) + " after " + fmt(it->second) + ")";
    }
    last[track] = t;
    return std::nullopt;
  }
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
};

template <class Row>
void sort_rows(std::vector<Row>& rows) {
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.t_s < b.t_s; });
}

}  // namespace

CsvRead<TrackRow> parse_track_rows(std::string_view text, const std::string& source, bool strict) {
  CsvRead<TrackRow> r;
  Reader rd{text, source, strict, &r.issues, {}, 0, 0, 0};
  rd.header({"t", "track_id", "lat", "lon"});
  const auto ct = *rd.col("t"), ck = *rd.col("track_id"), cla = *rd.col("lat"), clo = *rd.col("lon");
  OrderCheck order;
  std::string_view line;
  std::vector<std::string> f;
  while (rd.next(line)) {
    if (!split(line, f)) {
      rd.bad("unterminated quote");
      continue;
    }
    if (f.size() != rd.width) {
      rd.bad("expected " + std::to_string(rd.width) + " fields as in the header, found " + std::to_string(f.size()));
      continue;
    }
    auto t = number(f[ct]);
    auto lat = number(f[cla]);
    auto lon = number(f[clo]);
    std::string track = trim(f[ck]);
    if (!t) { rd.bad("t: expected a finite number, found '" + f[ct] + "'"); continue; }
    if (track.empty()) { rd.bad("track_id is empty"); continue; }
    if (!lat || *lat < -90 || *lat > 90) { rd.bad("lat: expected a number in [-90, 90], found '" + f[cla] + "'"); continue; }
    if (!lon || *lon < -180 || *lon > 180) { rd.bad("lon: expected a number in [-180, 180], found '" + f[clo] + "'"); continue; }
    if (auto problem = order.check(track, *t)) { rd.bad(*problem); continue; }
    r.rows.push_back({*t, std::move(track), *lat, *lon, rd.line_no});
  }
  sort_rows(r.rows);
  return r;
}

CsvRead<MatchedRow> parse_matched_rows(std::string_view text, const std::string& source, bool strict) {
  CsvRead<MatchedRow> r;
  Reader rd{text, source, strict, &r.issues, {}, 0, 0, 0};
  rd.header({"t", "track_id", "road_id", "direction", "s_m", "offset_m", "lane", "in_crossing", "p"});
  const auto ct = *rd.col("t"), ck = *rd.col("track_id"), cr = *rd.col("road_id"), cd = *rd.col("direction"),
             cs = *rd.col("s_m"), co = *rd.col("offset_m"), cl = *rd.col("lane"), cx = *rd.col("in_crossing"),
             cp = *rd.col("p");
  auto cxid = rd.col("crossing_id");
  auto cla = rd.col("lat"), clo = rd.col("lon");
  OrderCheck order;
  std::string_view line;
  std::vector<std::string> f;
  while (rd.next(line)) {
    if (!split(line, f)) { rd.bad("unterminated quote"); continue; }
    if (f.size() != rd.width) {
      rd.bad("expected " + std::to_string(rd.width) + " fields as in the header, found " + std::to_string(f.size()));
      continue;
    }
    MatchedRow m;
    m.line = rd.line_no;
    auto t = number(f[ct]);
    if (!t) { rd.bad("t: expected a finite number, found '" + f[ct] + "'"); continue; }
    m.t_s = *t;
    m.track = trim(f[ck]);
    if (m.track.empty()) { rd.bad("track_id is empty"); continue; }
    m.road = trim(f[cr]);
    std::string dir = trim(f[cd]);
    if (!m.road.empty()) {
      if (dir != "forward" && dir != "backward") { rd.bad("direction: expected forward or backward, found '" + dir + "'"); continue; }
      m.forward = dir == "forward";
      auto s = number(f[cs]), o = number(f[co]);
      if (!s || !o) { rd.bad("s_m/offset_m: expected finite numbers"); continue; }
      m.s_m = *s;
      m.offset_m = *o;
    }
    auto lane = number(f[cl]);
    m.lane = lane ? static_cast<int>(*lane) : -1;
    std::string x = trim(f[cx]);
    if (x != "0" && x != "1") { rd.bad("in_crossing: expected 0 or 1, found '" + x + "'"); continue; }
    m.in_crossing = x == "1";
    if (cxid) m.crossing = trim(f[*cxid]);
    if (m.in_crossing && m.crossing.empty()) m.crossing = "crossing";
    auto p = number(f[cp]);
    m.p = p ? *p : 0;
    if (cla && clo) {
      auto la = number(f[*cla]), lo = number(f[*clo]);
      if (la && lo && *la >= -90 && *la <= 90 && *lo >= -180 && *lo <= 180) {
        m.lat_deg = *la;
        m.lon_deg = *lo;
        m.has_position = true;
      }
    }
    if (auto problem = order.check(m.track, m.t_s)) { rd.bad(*problem); continue; }
    r.rows.push_back(std::move(m));
  }
  sort_rows(r.rows);
  return r;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(path + ": cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace kestrel::reasoning
