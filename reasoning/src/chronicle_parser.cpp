// Parser of the chronicle language (docs/CHRONICLES.md): tokens with line and column, recursive descent,
// STN closure (Floyd–Warshall) with the constraint that closes a negative cycle named in the error.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <set>
#include <sstream>

#include "kestrel/reasoning/chronicle.hpp"

namespace kestrel::reasoning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class Tok : std::uint8_t { kIdent, kVar, kNumber, kString, kPunct, kEnd };

struct Token {
  Tok kind = Tok::kEnd;
  std::string text;
  double number = 0;
  SourceLoc loc;
};

class Lexer {
 public:
  Lexer(std::string_view s, const std::string& file) : s_(s), file_(file) {}

  Token next() {
    skip();
    Token t;
    t.loc = {line_, col_};
    if (i_ >= s_.size()) return t;
    char c = s_[i_];
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      t.kind = Tok::kIdent;
      t.text = ident();
    } else if (c == '?') {
      adv();
      if (i_ >= s_.size() || !(std::isalpha(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_'))
        fail(t.loc, "expected a variable name after '?'");
      t.kind = Tok::kVar;
      t.text = ident();
    } else if (std::isdigit(static_cast<unsigned char>(c)) || (c == '.' && i_ + 1 < s_.size() &&
                                                               std::isdigit(static_cast<unsigned char>(s_[i_ + 1])))) {
      t.kind = Tok::kNumber;
      const char* b = s_.data() + i_;
      auto [p, ec] = std::from_chars(b, s_.data() + s_.size(), t.number);
      if (ec != std::errc() || !std::isfinite(t.number)) fail(t.loc, "malformed number");
      for (const char* q = b; q < p; ++q) adv();
      t.text = std::string(b, p);
    } else if (c == '"') {
      adv();
      t.kind = Tok::kString;
      while (i_ < s_.size() && s_[i_] != '"') {
        if (s_[i_] == '\n') fail(t.loc, "unterminated string");
        if (s_[i_] == '\\' && i_ + 1 < s_.size()) adv();
        t.text += s_[i_];
        adv();
      }
      if (i_ >= s_.size()) fail(t.loc, "unterminated string");
      adv();
    } else {
      t.kind = Tok::kPunct;
      static constexpr std::string_view kTwo[] = {"<=", ">=", "->"};
      for (auto two : kTwo) {
        if (s_.substr(i_, 2) == two) {
          t.text = std::string(two);
          adv();
          adv();
          return t;
        }
      }
      static constexpr std::string_view kOne = "(){}[],;=-+<>";
      if (kOne.find(c) == std::string_view::npos)
        fail(t.loc, std::string("unexpected character '") + (std::isprint(static_cast<unsigned char>(c)) ? std::string(1, c) : "\\x" + hex(c)) + "'");
      t.text = std::string(1, c);
      adv();
    }
    return t;
  }

  [[noreturn]] void fail(SourceLoc l, const std::string& m) const { throw ChronicleError(file_, l.line, l.col, m); }

 private:
  static std::string hex(char c) {
    static const char* d = "0123456789abcdef";
    auto u = static_cast<unsigned char>(c);
    return {d[u >> 4], d[u & 15]};
  }
  void adv() {
    if (s_[i_] == '\n') {
      ++line_;
      col_ = 1;
    } else {
      ++col_;
    }
    ++i_;
  }
  void skip() {
    while (i_ < s_.size()) {
      char c = s_[i_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        adv();
      } else if (c == '#' || (c == '/' && i_ + 1 < s_.size() && s_[i_ + 1] == '/')) {
        while (i_ < s_.size() && s_[i_] != '\n') adv();
      } else {
        break;
      }
    }
  }
  std::string ident() {
    std::size_t b = i_;
    while (i_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[i_])) || s_[i_] == '_')) adv();
    return std::string(s_.substr(b, i_ - b));
  }

  std::string_view s_;
  const std::string& file_;
  std::size_t i_ = 0;
  int line_ = 1, col_ = 1;
};

struct PendingConstraint {
  std::string from, to;  // to - from in [lo, hi]
  double lo, hi;
  SourceLoc loc_from, loc_to, loc;
};
struct PointRef {
  std::string name;
  SourceLoc loc;
};

class Parser {
 public:
  Parser(std::string_view text, const std::string& file, const Vocabulary& vocab, SymbolTable& sym,
         ChronicleSet& set)
      : lex_(text, file), file_(file), vocab_(vocab), sym_(sym), set_(set) {
    cur_ = lex_.next();
  }

  void parse_file() {
    while (cur_.kind != Tok::kEnd) parse_chronicle();
  }

 private:
  [[noreturn]] void fail(SourceLoc l, const std::string& m) const { lex_.fail(l, m); }
  [[noreturn]] void expected(const std::string& what) const {
    fail(cur_.loc, "expected " + what + ", found " + describe(cur_));
  }
  static std::string describe(const Token& t) {
    switch (t.kind) {
      case Tok::kEnd: return "end of file";
      case Tok::kString: return "string \"" + t.text + "\"";
      case Tok::kVar: return "variable ?" + t.text;
      default: return "'" + t.text + "'";
    }
  }
  void advance() { cur_ = lex_.next(); }
  bool is(std::string_view p) const {
    return (cur_.kind == Tok::kPunct || cur_.kind == Tok::kIdent) && cur_.text == p;
  }
  bool accept(std::string_view p) {
    if (!is(p)) return false;
    advance();
    return true;
  }
  void expect(std::string_view p) {
    if (!accept(p)) expected("'" + std::string(p) + "'");
  }
  std::string ident(const std::string& what) {
    if (cur_.kind != Tok::kIdent) expected(what);
    std::string s = cur_.text;
    advance();
    return s;
  }
  double number() {
    bool neg = accept("-");
    if (cur_.kind == Tok::kIdent && cur_.text == "inf") {
      advance();
      return neg ? -kInf : kInf;
    }
    if (cur_.kind != Tok::kNumber) expected("a number (seconds) or inf");
    double v = cur_.number;
    advance();
    return neg ? -v : v;
  }

  int var_index(const std::string& name, SourceLoc loc) {
    auto& vs = ch_.var_names;
    auto it = std::find(vs.begin(), vs.end(), name);
    if (it != vs.end()) return static_cast<int>(it - vs.begin());
    if (vs.size() >= static_cast<std::size_t>(kMaxVars))
      fail(loc, "too many variables in one chronicle (at most " + std::to_string(kMaxVars) + ")");
    vs.push_back(name);
    return static_cast<int>(vs.size() - 1);
  }

  int declare_point(const std::string& name, SourceLoc loc, bool arrival) {
    auto& ps = ch_.point_names;
    if (std::find(ps.begin(), ps.end(), name) != ps.end())
      fail(loc, "time point '" + name + "' is already bound by another event of this chronicle");
    if (ps.size() >= static_cast<std::size_t>(kMaxPoints))
      fail(loc, "too many time points in one chronicle (at most " + std::to_string(kMaxPoints) + ")");
    ps.push_back(name);
    ch_.point_is_arrival.push_back(arrival);
    return static_cast<int>(ps.size() - 1);
  }

  Pattern pattern(bool need_time) {
    Pattern p;
    p.loc = cur_.loc;
    std::string name = ident("an event name");
    p.name = sym_.intern(name);
    p.name_text = name;
    expect("(");
    if (!is(")")) {
      do {
        if (p.arity >= kMaxArgs) fail(cur_.loc, "too many arguments (at most " + std::to_string(kMaxArgs) + ")");
        Term t;
        if (cur_.kind == Tok::kVar) {
          t.is_var = true;
          t.var = static_cast<std::uint8_t>(var_index(cur_.text, cur_.loc));
        } else if (cur_.kind == Tok::kIdent || cur_.kind == Tok::kString || cur_.kind == Tok::kNumber) {
          t.constant = sym_.intern(cur_.text);
        } else {
          expected("a variable (?x) or a constant");
        }
        advance();
        p.args[p.arity++] = t;
      } while (accept(","));
    }
    expect(")");
    if (auto it = vocab_.find(name); it != vocab_.end() && it->second != p.arity)
      fail(p.loc, "event '" + name + "' takes " + std::to_string(it->second) + " argument(s), not " +
                      std::to_string(p.arity));
    if (!need_time) return p;
    if (accept("at")) {
      auto loc = cur_.loc;
      p.end_point = declare_point(ident("a time point name"), loc, true);
    } else if (accept("from")) {
      auto loc = cur_.loc;
      p.start_point = declare_point(ident("a time point name"), loc, false);
      expect("to");
      loc = cur_.loc;
      p.end_point = declare_point(ident("a time point name"), loc, true);
      constraints_.push_back({ch_.point_names[static_cast<std::size_t>(p.start_point)],
                              ch_.point_names[static_cast<std::size_t>(p.end_point)], 0, kInf, loc, loc, loc});
    } else {
      expected("'at <time point>' or 'from <time point> to <time point>'");
    }
    return p;
  }

  PointRef point_ref() {
    auto loc = cur_.loc;
    return {ident("a time point name"), loc};
  }

  void statement() {
    auto loc = cur_.loc;
    if (accept("event")) {
      if (ch_.patterns.size() >= static_cast<std::size_t>(kMaxPatterns))
        fail(loc, "too many events in one chronicle (at most " + std::to_string(kMaxPatterns) + ")");
      ch_.patterns.push_back(pattern(true));
    } else if (accept("no")) {
      if (ch_.windows.size() >= static_cast<std::size_t>(kMaxWindows))
        fail(loc, "too many non-occurrence windows (at most " + std::to_string(kMaxWindows) + ")");
      Window w;
      w.loc = loc;
      w.forbidden = pattern(false);
      expect("in");
      if (accept("(")) w.a_open = true;
      else expect("[");
      auto a = point_ref();
      w.a_offset = offset();
      expect(",");
      auto b = point_ref();
      w.b_offset = offset();
      if (accept(")")) w.b_open = true;
      else expect("]");
      window_refs_.push_back({a, b});
      ch_.windows.push_back(w);
    } else if (accept("report")) {
      do {
        ReportField f;
        auto floc = cur_.loc;
        f.name = ident("a field name");
        if (f.name == "type") fail(floc, "field 'type' is the chronicle's name and cannot be set");
        expect("=");
        if (cur_.kind == Tok::kString) {
          f.text = cur_.text;
          advance();
        } else {
          report_refs_.push_back({point_ref(), ch_.report.size()});
        }
        ch_.report.push_back(f);
      } while (accept(","));
    } else if (cur_.kind == Tok::kIdent) {
      auto a = point_ref();
      if (accept("-")) {
        auto b = point_ref();
        expect("in");
        expect("[");
        double lo = number();
        expect(",");
        double hi = number();
        expect("]");
        if (lo > hi) fail(loc, "empty interval [" + fmt(lo) + ", " + fmt(hi) + "]");
        // a - b in [lo, hi]  <=>  (a) - (b): to = a, from = b
        constraints_.push_back({b.name, a.name, lo, hi, b.loc, a.loc, loc});
      } else {
        std::string op;
        for (auto o : {"<=", ">=", "<", ">", "="}) {
          if (accept(o)) {
            op = o;
            break;
          }
        }
        if (op.empty()) expected("'-', '<', '<=', '>', '>=' or '=' after a time point");
        auto b = point_ref();
        double c = offset();
        // a OP b + c  <=>  a - b OP c
        double lo = -kInf, hi = kInf;
        if (op == "<" || op == "<=") hi = c;
        else if (op == ">" || op == ">=") lo = c;
        else lo = hi = c;
        constraints_.push_back({b.name, a.name, lo, hi, b.loc, a.loc, loc});
      }
    } else {
      expected("'event', 'no', 'report', a constraint or '}'");
    }
    accept(";");
  }

  double offset() {
    if (accept("+")) return number();
    if (is("-")) {
      advance();
      return -number();
    }
    return 0;
  }

  static std::string fmt(double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  }

  int resolve(const PointRef& r) const {
    auto& ps = ch_.point_names;
    auto it = std::find(ps.begin(), ps.end(), r.name);
    if (it == ps.end())
      fail(r.loc, "unknown time point '" + r.name + "' (time points are bound by 'event ... at NAME')");
    return static_cast<int>(it - ps.begin());
  }

  void parse_chronicle() {
    ch_ = Chronicle{};
    constraints_.clear();
    window_refs_.clear();
    report_refs_.clear();
    ch_.file = file_;
    ch_.loc = cur_.loc;
    if (accept("private")) ch_.is_private = true;
    if (!accept("chronicle")) expected("'chronicle'");
    auto name_loc = cur_.loc;
    ch_.name = ident("a chronicle name");
    if (vocab_.count(ch_.name))
      fail(name_loc, "'" + ch_.name + "' is a primitive event of the stream; choose another chronicle name");
    ch_.name_symbol = sym_.intern(ch_.name);
    expect("(");
    std::vector<std::pair<std::string, SourceLoc>> params;
    if (!is(")")) {
      do {
        if (cur_.kind != Tok::kVar) expected("a parameter variable (?name)");
        for (auto& p : params)
          if (p.first == cur_.text) fail(cur_.loc, "parameter ?" + cur_.text + " given twice");
        params.push_back({cur_.text, cur_.loc});
        ch_.params.push_back(static_cast<std::uint8_t>(var_index(cur_.text, cur_.loc)));
        advance();
      } while (accept(","));
    }
    expect(")");
    if (ch_.params.size() > static_cast<std::size_t>(kMaxArgs))
      fail(name_loc, "a chronicle has at most " + std::to_string(kMaxArgs) + " parameters");
    expect("{");
    while (!is("}")) {
      if (cur_.kind == Tok::kEnd) expected("'}' closing chronicle " + ch_.name);
      statement();
    }
    auto close_loc = cur_.loc;
    advance();
    if (ch_.patterns.empty()) fail(close_loc, "chronicle " + ch_.name + " has no event");
    // Parameters must be bound by events.
    std::vector<bool> bound(ch_.var_names.size(), false);
    for (const auto& p : ch_.patterns)
      for (int i = 0; i < p.arity; ++i)
        if (p.args[static_cast<std::size_t>(i)].is_var) bound[p.args[static_cast<std::size_t>(i)].var] = true;
    for (std::size_t i = 0; i < params.size(); ++i)
      if (!bound[ch_.params[i]])
        fail(params[i].second, "parameter ?" + params[i].first + " is not bound by any event of the chronicle");
    for (std::size_t w = 0; w < ch_.windows.size(); ++w) {
      ch_.windows[w].a_point = resolve(window_refs_[w].first);
      ch_.windows[w].b_point = resolve(window_refs_[w].second);
    }
    for (auto& [ref, idx] : report_refs_) ch_.report[idx].point = resolve(ref);
    close_stn();
    choose_extent();
    set_.chronicles.push_back(std::move(ch_));
  }

  void close_stn() {
    const std::size_t n = ch_.point_names.size();
    auto& d = ch_.dist;
    d.assign(n, std::vector<double>(n, kInf));
    for (std::size_t i = 0; i < n; ++i) d[i][i] = 0;
    for (const auto& c : constraints_) {
      int from = resolve({c.from, c.loc_from});
      int to = resolve({c.to, c.loc_to});
      auto f = static_cast<std::size_t>(from), t = static_cast<std::size_t>(to);
      d[f][t] = std::min(d[f][t], c.hi);
      d[t][f] = std::min(d[t][f], -c.lo);
      floyd_warshall();
      for (std::size_t i = 0; i < n; ++i)
        if (d[i][i] < 0)
          fail(c.loc, "inconsistent temporal constraints: with this constraint no assignment of times "
                      "satisfies the chronicle (negative cycle through " + ch_.point_names[i] + ")");
    }
    floyd_warshall();
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (ch_.point_is_arrival[i] && ch_.point_is_arrival[j] && d[i][j] == kInf)
          fail(ch_.loc, "chronicle " + ch_.name + ": time point " + ch_.point_names[j] +
                            " has no upper bound relative to " + ch_.point_names[i] +
                            "; add a constraint such as `" + ch_.point_names[j] + " - " + ch_.point_names[i] +
                            " in [0, 60]` so partial instances expire");
    for (const auto& w : ch_.windows) {
      auto a = static_cast<std::size_t>(w.a_point), b = static_cast<std::size_t>(w.b_point);
      // The window must not be empty in every solution.
      if (d[a][b] + w.b_offset - w.a_offset < 0)
        fail(w.loc, "non-occurrence window is empty in every solution of the constraints");
    }
  }

  void floyd_warshall() {
    auto& d = ch_.dist;
    const std::size_t n = d.size();
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          if (d[i][k] + d[k][j] < d[i][j]) d[i][j] = d[i][k] + d[k][j];
  }

  void choose_extent() {
    int start = -1, end = -1;
    for (const auto& f : ch_.report) {
      if (f.point < 0) continue;
      if (f.name == "t") start = end = f.point;
      if (f.name == "t_start") start = f.point;
      if (f.name == "t_end") end = f.point;
    }
    const auto& first = ch_.patterns.front();
    const auto& last = ch_.patterns.back();
    if (start < 0) start = first.start_point >= 0 ? first.start_point : first.end_point;
    if (end < 0) end = last.end_point;
    ch_.start_point = start;
    ch_.end_point = end;
    bool has_time = std::any_of(ch_.report.begin(), ch_.report.end(), [](auto& f) { return f.point >= 0; });
    if (!has_time) {
      if (start == end) ch_.report.insert(ch_.report.begin(), ReportField{"t", start, {}});
      else {
        ch_.report.insert(ch_.report.begin(), ReportField{"t_end", end, {}});
        ch_.report.insert(ch_.report.begin(), ReportField{"t_start", start, {}});
      }
    }
  }

  Lexer lex_;
  const std::string& file_;
  const Vocabulary& vocab_;
  SymbolTable& sym_;
  ChronicleSet& set_;
  Token cur_;
  Chronicle ch_;
  std::vector<PendingConstraint> constraints_;
  std::vector<std::pair<PointRef, PointRef>> window_refs_;
  std::vector<std::pair<PointRef, std::size_t>> report_refs_;
};

}  // namespace

void parse_chronicles(std::string_view text, const std::string& file, const Vocabulary& vocabulary,
                      SymbolTable& symbols, ChronicleSet& set) {
  Parser p(text, file, vocabulary, symbols, set);
  p.parse_file();
}

void load_chronicle_file(const std::string& path, const Vocabulary& vocabulary, SymbolTable& symbols,
                         ChronicleSet& set) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ChronicleError(path, 0, 0, "cannot read the file");
  std::ostringstream s;
  s << in.rdbuf();
  parse_chronicles(s.str(), path, vocabulary, symbols, set);
}

void finalize_chronicles(ChronicleSet& set, const Vocabulary& vocabulary) {
  auto& cs = set.chronicles;
  std::map<std::string, std::vector<std::size_t>, std::less<>> by_name;
  for (std::size_t i = 0; i < cs.size(); ++i) by_name[cs[i].name].push_back(i);
  for (auto& [name, idx] : by_name)
    for (std::size_t i : idx)
      if (cs[i].params.size() != cs[idx[0]].params.size())
        throw ChronicleError(cs[i].file, cs[i].loc.line, cs[i].loc.col,
                             "chronicle " + name + " is defined elsewhere with a different number of parameters");
  std::string known;
  for (auto& [k, a] : vocabulary) known += (known.empty() ? "" : ", ") + k;
  // Every event name is a primitive event or a chronicle of the set, with the right arity.
  std::vector<std::vector<std::size_t>> deps(cs.size());
  for (std::size_t ci = 0; ci < cs.size(); ++ci) {
    const auto& c = cs[ci];
    auto check = [&](const Pattern& p, bool positive) {
      if (vocabulary.count(p.name_text)) return;
      auto it = by_name.find(p.name_text);
      if (it == by_name.end())
        throw ChronicleError(c.file, p.loc.line, p.loc.col,
                             "unknown event '" + p.name_text + "': neither a primitive event of the stream (" +
                                 known + ") nor a chronicle");
      const auto& def = cs[it->second[0]];
      if (def.params.size() != p.arity)
        throw ChronicleError(c.file, p.loc.line, p.loc.col,
                             "chronicle " + p.name_text + " has " + std::to_string(def.params.size()) +
                                 " parameter(s), used here with " + std::to_string(p.arity));
      for (std::size_t u : it->second) {
        if (u == ci)
          throw ChronicleError(c.file, p.loc.line, p.loc.col,
                               "chronicle " + c.name + " uses itself; recursive chronicles are not supported");
        deps[ci].push_back(u);
      }
      (void)positive;
    };
    for (const auto& p : c.patterns) check(p, true);
    for (const auto& w : c.windows) check(w.forbidden, false);
  }
  // Topological order (used chronicles first); a cycle is an error at a use inside it.
  std::vector<int> state(cs.size(), 0);  // 0 new, 1 on stack, 2 done
  std::vector<std::size_t> order;
  // The chain of chronicles using chronicles is bounded (kMaxChronicleNesting): recognition, explanations
  // and this search recurse along it.
  auto visit = [&](std::size_t i, int depth, auto& self) -> void {
    if (state[i] == 2) return;
    if (state[i] == 1)
      throw ChronicleError(cs[i].file, cs[i].loc.line, cs[i].loc.col,
                           "chronicle " + cs[i].name + " is part of a cycle of chronicles using each other");
    if (depth > kMaxChronicleNesting)
      throw ChronicleError(cs[i].file, cs[i].loc.line, cs[i].loc.col,
                           "chronicle " + cs[i].name + " ends a chain of more than " +
                               std::to_string(kMaxChronicleNesting) + " chronicles using each other (at most " +
                               std::to_string(kMaxChronicleNesting) + ")");
    state[i] = 1;
    for (std::size_t d : deps[i]) self(d, depth + 1, self);
    state[i] = 2;
    order.push_back(i);
  };
  for (std::size_t i = 0; i < cs.size(); ++i) visit(i, 1, visit);
  // (The search above goes deep only when a chain is defined top first; the longest chain, whatever
  // the order of definition:)
  std::vector<int> chain(cs.size(), 1);
  for (std::size_t i : order) {
    for (std::size_t d : deps[i]) chain[i] = std::max(chain[i], chain[d] + 1);
    if (chain[i] > kMaxChronicleNesting)
      throw ChronicleError(cs[i].file, cs[i].loc.line, cs[i].loc.col,
                           "chronicle " + cs[i].name + " ends a chain of more than " +
                               std::to_string(kMaxChronicleNesting) + " chronicles using each other (at most " +
                               std::to_string(kMaxChronicleNesting) + ")");
  }
  std::vector<Chronicle> sorted;
  std::vector<int> new_index(cs.size());
  for (std::size_t k = 0; k < order.size(); ++k) new_index[order[k]] = static_cast<int>(k);
  for (std::size_t k : order) sorted.push_back(std::move(cs[k]));
  for (std::size_t k = 0; k < order.size(); ++k) {
    sorted[k].uses.clear();
    for (std::size_t d : deps[order[k]]) sorted[k].uses.push_back(new_index[d]);
  }
  cs = std::move(sorted);
}

}  // namespace kestrel::reasoning
