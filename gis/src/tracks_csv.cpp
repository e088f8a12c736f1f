// The tracks and matched CSV readers and the matched CSV writer (tracks_csv.hpp): one record splitter
// with bounded lines and columns, one row-checking policy, errors as core::InputError.
#include "kestrel/gis/tracks_csv.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <unordered_map>

namespace kestrel::gis {

namespace {

struct Field {
  std::string text;  // trimmed
  int column = 1;    // 1-based byte column of the field's first byte in its line
};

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

std::string shown(const std::string& v) { return v.size() > 40 ? v.substr(0, 40) + "..." : v; }

// Splits a text into CSV records (RFC 4180 quotes; quoted fields may span lines). A physical line
// longer than max_line_bytes or a record of more than max_columns fields is an error at once, before
// its memory is taken.
class Records {
 public:
  Records(std::string_view text, const std::string& source, const CsvReadOptions& o) : text_(text), source_(source), opt_(o) {
    if (text_.size() >= 3 && static_cast<unsigned char>(text_[0]) == 0xEF &&
        static_cast<unsigned char>(text_[1]) == 0xBB && static_cast<unsigned char>(text_[2]) == 0xBF)
      pos_ = line_start_ = 3;  // a UTF-8 byte-order mark
  }

  /// The next non-blank record and the line it starts on; false at the end.
  bool next(std::vector<Field>& out, int& record_line) {
    while (pos_ < text_.size()) {
      record_line = line_;
      split(out);
      if (out.size() == 1 && out[0].text.empty()) continue;  // a blank line
      return true;
    }
    return false;
  }

 private:
  [[noreturn]] void fail(int line, std::size_t column, const std::string& what) const {
    throw core::InputError(source_, line, static_cast<int>(column), what);
  }
  void check_line_length() const {
    if (pos_ - line_start_ > opt_.max_line_bytes)
      fail(line_, opt_.max_line_bytes + 1, "expected a line of at most " + std::to_string(opt_.max_line_bytes) + " bytes");
  }
  void split(std::vector<Field>& out) {
    out.clear();
    std::string cur;
    bool quoted = false, was_quoted = false, newline = false;
    int quote_line = line_;
    std::size_t quote_col = 1;
    auto column = [&] { return static_cast<int>(pos_ - line_start_ + 1); };
    int field_col = column();
    auto end_field = [&] {
      if (out.size() >= opt_.max_columns)
        fail(line_, static_cast<std::size_t>(field_col), "expected at most " + std::to_string(opt_.max_columns) + " columns");
      out.push_back({trim(std::move(cur)), field_col});
      cur.clear();
      was_quoted = false;
    };
    while (pos_ < text_.size()) {
      const char c = text_[pos_++];
      check_line_length();
      if (quoted) {
        if (c == '"') {
          if (pos_ < text_.size() && text_[pos_] == '"') {
            cur.push_back('"');
            ++pos_;
          } else {
            quoted = false;
          }
        } else {
          if (c == '\n') {
            ++line_;
            line_start_ = pos_;
          }
          cur.push_back(c);
        }
        continue;
      }
      if (c == '"' && cur.find_first_not_of(" \t") == std::string::npos && !was_quoted) {
        quoted = was_quoted = true;
        quote_line = line_;
        quote_col = pos_ - line_start_;
        cur.clear();
        continue;
      }
      if (c == ',') {
        end_field();
        field_col = column();
        continue;
      }
      if (c == '\r') continue;
      if (c == '\n') {
        newline = true;
        break;
      }
      cur.push_back(c);
    }
    if (quoted) fail(quote_line, quote_col, "unterminated quoted field: expected a closing '\"'");
    end_field();
    if (newline) {  // (after the record's last field, whose errors name this line)
      ++line_;
      line_start_ = pos_;
    }
  }

  std::string_view text_;
  const std::string& source_;
  const CsvReadOptions& opt_;
  std::size_t pos_ = 0, line_start_ = 0;
  int line_ = 1;
};

// The header's columns by name (lower-case, with aliases mapped to the canonical name).
struct Header {
  std::unordered_map<std::string, std::size_t> at;
  std::size_t width = 0;
  int line = 0;
  std::optional<std::size_t> find(const std::string& name) const {
    auto it = at.find(name);
    return it == at.end() ? std::nullopt : std::optional(it->second);
  }
};

std::string canonical(const std::string& h) {
  static const std::unordered_map<std::string, std::string> alias = {
      {"t_s", "t"}, {"id", "track_id"}, {"lat_deg", "lat"}, {"latitude", "lat"}, {"lon_deg", "lon"}, {"longitude", "lon"}};
  auto it = alias.find(h);
  return it == alias.end() ? h : it->second;
}

Header read_header(Records& rec, const std::string& source, const std::vector<std::string>& required) {
  std::string list;
  for (const auto& r : required) list += (list.empty() ? "" : ",") + r;
  std::vector<Field> f;
  Header h;
  if (!rec.next(f, h.line)) throw core::InputError(source, "empty file: expected a header row with " + list);
  for (std::size_t i = 0; i < f.size(); ++i) h.at.emplace(canonical(lower(f[i].text)), i);
  h.width = f.size();
  for (const auto& r : required)
    if (!h.find(r)) throw core::InputError(source, h.line, 0, "header: expected a column '" + r + "' (needs at least " + list + ")");
  return h;
}

// Applies the policy to one bad row: throws, or keeps the error and reports the row as left out.
struct Policy {
  const std::string& source;
  const CsvReadOptions& opt;
  std::vector<core::InputError>& skipped;
  void bad(int line, int column, const std::string& what) {
    core::InputError e(source, line, column, what);
    if (!opt.skip_bad_rows) throw e;
    skipped.push_back(std::move(e));
  }
};

std::optional<double> number(const std::string& v) {
  double d = 0;
  auto [p, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
  if (v.empty() || ec != std::errc() || p != v.data() + v.size() || !std::isfinite(d)) return std::nullopt;
  return d;
}

// Checks one row's shape and its numbers; each returns false after reporting the problem.
struct Row {
  const std::vector<Field>& f;
  int line;
  Policy& policy;
  bool width(std::size_t expected) {
    if (f.size() == expected) return true;
    policy.bad(line, 0, "expected " + std::to_string(expected) + " fields as in the header, found " + std::to_string(f.size()));
    return false;
  }
  bool num(std::size_t c, const char* name, double lo, double hi, const char* range, double& out) {
    auto d = number(f[c].text);
    if (!d) {
      policy.bad(line, f[c].column, std::string(name) + ": expected a finite number, found '" + shown(f[c].text) + "'");
      return false;
    }
    if (*d < lo || *d > hi) {
      policy.bad(line, f[c].column, std::string(name) + ": expected " + range + ", found '" + shown(f[c].text) + "'");
      return false;
    }
    out = *d;
    return true;
  }
  bool time(std::size_t c, double& out) { return num(c, "t", -kMaxTimeS, kMaxTimeS, "a time in seconds within +-1e10", out); }
  bool id(std::size_t c, std::string& out) {
    if (f[c].text.empty()) {
      policy.bad(line, f[c].column, "track_id: expected a non-empty id");
      return false;
    }
    out = f[c].text;
    return true;
  }
};

// Time order within each track: no step backwards, no repeated time.
struct OrderCheck {
  std::unordered_map<std::string, double> last;
  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }
  bool check(Row& row, std::size_t t_col, const std::string& track, double t) {
    auto [it, fresh] = last.try_emplace(track, t);
    if (fresh) return true;
    if (t == it->second) {
      row.policy.bad(row.line, row.f[t_col].column, "t: duplicate row for track '" + track + "' at t=" + fmt(t));
      return false;
    }
    if (t < it->second) {
      row.policy.bad(row.line, row.f[t_col].column,
                     "t: time goes backwards within track '" + track + "' (t=" + fmt(t) + " after " + fmt(it->second) + ")");
      return false;
    }
    it->second = t;
    return true;
  }
};

}  // namespace

CsvRows<TrackRow> parse_track_rows(std::string_view text, const std::string& source, const CsvReadOptions& options) {
  CsvRows<TrackRow> out;
  Records rec(text, source, options);
  const Header h = read_header(rec, source, {"t", "track_id", "lat", "lon"});
  const std::size_t ct = *h.find("t"), ck = *h.find("track_id"), cla = *h.find("lat"), clo = *h.find("lon");
  Policy policy{source, options, out.skipped};
  OrderCheck order;
  std::vector<Field> f;
  int line = 0;
  while (rec.next(f, line)) {
    Row row{f, line, policy};
    TrackRow r;
    r.line = line;
    if (!row.width(h.width) || !row.time(ct, r.obs.t_s) || !row.id(ck, r.obs.track_id) ||
        !row.num(cla, "lat", -90, 90, "a latitude in [-90, 90]", r.obs.lat_deg) ||
        !row.num(clo, "lon", -180, 180, "a longitude in [-180, 180]", r.obs.lon_deg) ||
        !order.check(row, ct, r.obs.track_id, r.obs.t_s))
      continue;
    out.rows.push_back(std::move(r));
  }
  return out;
}

CsvRows<MatchedRow> parse_matched_rows(std::string_view text, const std::string& source, const CsvReadOptions& options) {
  CsvRows<MatchedRow> out;
  Records rec(text, source, options);
  const Header h =
      read_header(rec, source, {"t", "track_id", "road_id", "direction", "s_m", "offset_m", "lane", "in_crossing", "p"});
  const std::size_t ct = *h.find("t"), ck = *h.find("track_id"), cr = *h.find("road_id"), cd = *h.find("direction"),
                    cs = *h.find("s_m"), co = *h.find("offset_m"), cl = *h.find("lane"), cx = *h.find("in_crossing"),
                    cp = *h.find("p");
  const auto cxid = h.find("crossing_id"), cla = h.find("lat"), clo = h.find("lon");
  Policy policy{source, options, out.skipped};
  OrderCheck order;
  std::vector<Field> f;
  int line = 0;
  constexpr double kMaxRoadM = 1e7;
  while (rec.next(f, line)) {
    Row row{f, line, policy};
    MatchedRow m;
    m.line = line;
    if (!row.width(h.width) || !row.time(ct, m.t_s) || !row.id(ck, m.track)) continue;
    m.road = f[cr].text;
    if (!m.road.empty()) {
      const std::string& dir = f[cd].text;
      if (dir != "forward" && dir != "backward") {
        policy.bad(line, f[cd].column, "direction: expected forward or backward, found '" + shown(dir) + "'");
        continue;
      }
      m.forward = dir == "forward";
      if (!row.num(cs, "s_m", -kMaxRoadM, kMaxRoadM, "metres within +-1e7", m.s_m) ||
          !row.num(co, "offset_m", -kMaxRoadM, kMaxRoadM, "metres within +-1e7", m.offset_m))
        continue;
    }
    double lane = -1;
    if (!f[cl].text.empty() && (!row.num(cl, "lane", -1, 255, "a lane number in [-1, 255]", lane))) continue;
    if (lane != std::floor(lane)) {
      policy.bad(line, f[cl].column, "lane: expected a whole number, found '" + shown(f[cl].text) + "'");
      continue;
    }
    m.lane = static_cast<int>(lane);
    const std::string& x = f[cx].text;
    if (x != "0" && x != "1") {
      policy.bad(line, f[cx].column, "in_crossing: expected 0 or 1, found '" + shown(x) + "'");
      continue;
    }
    m.in_crossing = x == "1";
    if (cxid) m.crossing = f[*cxid].text;
    if (m.in_crossing && m.crossing.empty()) m.crossing = "crossing";
    if (!f[cp].text.empty() && !row.num(cp, "p", 0, 1, "a probability in [0, 1]", m.p)) continue;
    if (cla && clo && !(f[*cla].text.empty() && f[*clo].text.empty())) {
      if (!row.num(*cla, "lat", -90, 90, "a latitude in [-90, 90]", m.lat_deg) ||
          !row.num(*clo, "lon", -180, 180, "a longitude in [-180, 180]", m.lon_deg))
        continue;
      m.has_position = true;
    }
    if (!order.check(row, ct, m.track, m.t_s)) continue;
    out.rows.push_back(std::move(m));
  }
  return out;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::InputError(path, "cannot open the file");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw core::InputError(path, "reading the file failed");
  return std::move(s).str();
}

std::vector<Observation> parse_tracks_csv(std::string_view text, const std::string& source) {
  auto read = parse_track_rows(text, source);
  std::vector<Observation> out;
  out.reserve(read.rows.size());
  for (auto& r : read.rows) out.push_back(std::move(r.obs));
  return out;
}

std::vector<Observation> read_tracks_csv(const std::string& path) { return parse_tracks_csv(read_text_file(path), path); }

std::string_view matched_csv_header() { return "t,track_id,road_id,direction,s_m,offset_m,lane,in_crossing,p"; }

std::string format_matched_row(const MatchResult& m) {
  auto quote = [](const std::string& s) {
    if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) {
      if (c == '"') q += '"';
      q += c;
    }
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
