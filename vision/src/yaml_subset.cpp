// See yaml_subset.hpp. A recursive-descent reader over the characters, tracking line and column; every
// loop consumes input or ends, so a malformed file is an error and never a hang.
#include "yaml_subset.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string_view>
#include <unordered_set>

#include "kestrel/core/input_error.hpp"

namespace kestrel::vision::detail {

namespace {

using core::InputError;

constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxNodes = 1000000;

bool is_digits(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// [-+]? (digits [. digits?] | . digits) ([eE] [-+]? digits)?
bool is_decimal(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  std::size_t a = i;
  while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
  const bool int_digits = i > a;
  bool frac_digits = false;
  if (i < s.size() && s[i] == '.') {
    ++i;
    a = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
    frac_digits = i > a;
  }
  if (!int_digits && !frac_digits) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    if (!is_digits(s.substr(i))) return false;
    return true;
  }
  return i == s.size();
}

bool is_special_real(std::string_view s, double* v) {
  double sign = 1;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    if (s[0] == '-') sign = -1;
    s.remove_prefix(1);
  }
  if (s == ".inf" || s == ".Inf" || s == ".INF") {
    if (v) *v = sign * std::numeric_limits<double>::infinity();
    return true;
  }
  if (sign > 0 && (s == ".nan" || s == ".NaN" || s == ".NAN")) {
    if (v) *v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  return false;
}

bool is_sep(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\0'; }

void append_utf8(std::string& out, unsigned long cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xC0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xE0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (cp & 0x3F));
  }
}

class Parser {
 public:
  Parser(std::string text, const std::string& source) : s_(std::move(text)), src_(source) {}

  YamlNode document() {
    check_characters();
    skip_blank();
    if (at("%YAML")) {
      while (!eof() && peek() != '\n') ++i_;
    } else if (peek() == '%') {
      fail("only a %YAML directive, on the first line");
    }
    skip_blank();
    if (peek() == '%') fail("only one %YAML directive, on the first line");
    if (at("---") && is_sep(peek(3))) i_ += 3;
    YamlNode root = node(-1, 0, true);
    skip_blank();
    if (at("...") && is_sep(peek(3))) {
      i_ += 3;
      skip_blank();
    }
    if (!eof()) {
      if (at("---")) fail("one YAML document (a second '---' found)");
      fail("unexpected content here (check the indentation)");
    }
    return root;
  }

 private:
  std::string s_;
  const std::string& src_;
  std::size_t i_ = 0;
  int line_ = 1;
  std::size_t line_start_ = 0;
  std::size_t nodes_ = 0;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(src_, line_, static_cast<int>(i_ - line_start_) + 1, "not valid YAML here, expected " + what);
  }
  int col() const { return static_cast<int>(i_ - line_start_); }
  bool eof() const { return i_ >= s_.size(); }
  char peek(std::size_t k = 0) const { return i_ + k < s_.size() ? s_[i_ + k] : '\0'; }
  bool at(std::string_view w) const { return s_.compare(i_, w.size(), w) == 0; }
  void newline() {
    ++i_;
    ++line_;
    line_start_ = i_;
  }
  bool fresh_line() const {
    for (std::size_t k = line_start_; k < i_; ++k)
      if (s_[k] != ' ') return false;
    return true;
  }

  // Control characters are refused up front (CR LF is read as LF).
  void check_characters() {
    std::string out;
    out.reserve(s_.size());
    for (std::size_t k = 0; k < s_.size(); ++k) {
      const auto c = static_cast<unsigned char>(s_[k]);
      if (c == '\r' && k + 1 < s_.size() && s_[k + 1] == '\n') continue;
      if ((c < 0x20 && c != '\t' && c != '\n') || c == 0x7F) {
        i_ = k;
        fail("text (a control character, byte " + std::to_string(c) + ", found)");
      }
      if (c == '\n') {
        ++line_;
        line_start_ = k + 1;
      }
      out += static_cast<char>(c);
    }
    s_ = std::move(out);
    i_ = 0;
    line_ = 1;
    line_start_ = 0;
  }

  void skip_spaces() {
    while (peek() == ' ' || peek() == '\t') ++i_;
  }
  void skip_comment() {
    if (peek() == '#')
      while (!eof() && peek() != '\n') ++i_;
  }
  // Spaces, comments and line breaks; a tab in the indentation of a line with content is refused
  // (inside a flow collection, where indentation means nothing, tabs are spaces).
  void skip_blank(bool flow = false) {
    for (;;) {
      while (peek() == ' ') ++i_;
      if (peek() == '\t') {
        const bool indent = !flow && fresh_line();
        skip_spaces();
        if (indent && !eof() && peek() != '\n' && peek() != '#') fail("spaces for indentation (a tab found)");
        continue;
      }
      if (peek() == '#' && (i_ == line_start_ || s_[i_ - 1] == ' ' || s_[i_ - 1] == '\t')) {
        skip_comment();
        continue;
      }
      if (peek() == '\n') {
        newline();
        continue;
      }
      return;
    }
  }
  void end_of_line() {
    skip_spaces();
    skip_comment();
    if (!eof() && peek() != '\n') fail("the end of the line after a value");
  }
  void count(int depth) {
    if (depth > kMaxDepth) fail("at most " + std::to_string(kMaxDepth) + " levels of nesting");
    if (++nodes_ > kMaxNodes) fail("at most " + std::to_string(kMaxNodes) + " values");
  }

  std::string tag() {
    const std::size_t a = i_;
    while (!eof() && !is_sep(peek())) ++i_;
    std::string t = s_.substr(a, i_ - a);
    t.erase(0, t.find_first_not_of('!'));
    if (t.empty()) fail("a tag name after '!'");
    return t;
  }

  void refuse_indicator(char c) {
    if (c == '|' || c == '>') fail("a value (block scalars '|' and '>' are not read; quote the text)");
    if (c == '&' || c == '*') fail("a value (anchors and aliases are not read)");
    if (c == '?') fail("a value (complex keys '?' are not read)");
    if (c == '@' || c == '`') fail("a value ('" + std::string(1, c) + "' is reserved)");
    if (c == '%') fail("a value ('%' starts a directive, allowed only on the first line)");
    if (c == ']' || c == '}' || c == ',') fail(std::string("a value, not '") + c + "'");
  }

  // A quoted scalar: the opening quote is at i_.
  std::string quoted() {
    const char q = peek();
    ++i_;
    std::string out;
    for (;;) {
      if (eof()) fail(std::string("a closing ") + (q == '"' ? "double" : "single") + " quote");
      const char c = peek();
      if (c == '\n') {  // folded: a line break is a space, the next line's indentation dropped
        while (!out.empty() && (out.back() == ' ' || out.back() == '\t')) out.pop_back();
        newline();
        skip_spaces();
        if (peek() == '\n') {
          out += '\n';
        } else {
          out += ' ';
        }
        continue;
      }
      if (q == '\'') {
        ++i_;
        if (c == '\'') {
          if (peek() == '\'') {
            out += '\'';
            ++i_;
            continue;
          }
          return out;
        }
        out += c;
        continue;
      }
      ++i_;
      if (c == '"') return out;
      if (c != '\\') {
        out += c;
        continue;
      }
      const char e = peek();
      if (eof()) fail("an escape after '\\'");
      ++i_;
      switch (e) {
        case '0': out += '\0'; break;
        case 'a': out += '\a'; break;
        case 'b': out += '\b'; break;
        case 't': case '\t': out += '\t'; break;
        case 'n': out += '\n'; break;
        case 'v': out += '\v'; break;
        case 'f': out += '\f'; break;
        case 'r': out += '\r'; break;
        case 'e': out += '\x1b'; break;
        case ' ': case '"': case '/': case '\\': out += e; break;
        case 'x': case 'u': case 'U': {
          const std::size_t n = e == 'x' ? 2 : e == 'u' ? 4 : 8;
          unsigned long cp = 0;
          for (std::size_t k = 0; k < n; ++k) {
            const char h = peek();
            int d = h >= '0' && h <= '9' ? h - '0' : h >= 'a' && h <= 'f' ? h - 'a' + 10 : h >= 'A' && h <= 'F' ? h - 'A' + 10 : -1;
            if (d < 0) fail(std::to_string(n) + " hexadecimal digits after '\\" + e + "'");
            cp = cp * 16 + static_cast<unsigned long>(d);
            ++i_;
          }
          if (cp > 0x10FFFF) fail("a Unicode code point of at most U+10FFFF");
          append_utf8(out, cp);
          break;
        }
        case '\n':  // an escaped line break joins the lines
          --i_;
          newline();
          skip_spaces();
          break;
        default: fail(std::string("a known escape, not '\\") + e + "'");
      }
    }
  }

  // A plain scalar: in block context it ends at a line break, " #" or ": "; in flow context also at
  // , [ ] { }. Trailing spaces are dropped.
  std::string plain(bool flow) {
    const std::size_t a = i_;
    while (!eof()) {
      const char c = peek();
      if (c == '\n') break;
      if (c == '#' && i_ > a && (s_[i_ - 1] == ' ' || s_[i_ - 1] == '\t')) break;
      if (c == ':' && (is_sep(peek(1)) || (flow && std::string_view(",[]{}").find(peek(1)) != std::string_view::npos))) break;
      if (flow && std::string_view(",[]{}").find(c) != std::string_view::npos) break;
      ++i_;
    }
    std::string t = s_.substr(a, i_ - a);
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
    return t;
  }

  YamlNode scalar(std::string text, bool q, int line) {
    YamlNode n;
    n.kind = YamlNode::Kind::Scalar;
    n.text = std::move(text);
    n.quoted = q;
    n.line = line;
    return n;
  }

  // A node at i_ (after skip_blank if it starts on a later line). `parent` is the indentation of the
  // enclosing block; a node on a new line must be indented more. `block`: block collections may
  // start here (false on the line of a mapping key).
  YamlNode node(int parent, int depth, bool block) {
    skip_blank();
    YamlNode empty;
    empty.line = line_;
    if (eof() || (fresh_line() && col() <= parent)) return empty;
    if (at("...") && col() == 0 && is_sep(peek(3))) return empty;
    count(depth);
    const int c = col();
    const int line = line_;
    const char ch = peek();
    if (ch == '!') {
      std::string t = tag();
      skip_spaces();
      skip_comment();
      YamlNode n = (eof() || peek() == '\n') ? node(parent, depth + 1, true) : node(parent, depth + 1, block);
      if (!n.tag.empty()) fail("one tag per value");
      n.tag = std::move(t);
      n.line = line;
      return n;
    }
    if (ch == '-' && is_sep(peek(1))) {
      if (!block) fail("a value (a block sequence cannot start on the line of its key)");
      return sequence(c, depth);
    }
    if (ch == '[' || ch == '{') {
      YamlNode n = flow(depth);
      skip_spaces();
      if (peek() == ':') fail("a key that is a scalar, not a flow collection");
      end_of_line();
      return n;
    }
    refuse_indicator(ch);
    const bool q = ch == '"' || ch == '\'';
    std::string text = q ? quoted() : plain(false);
    skip_spaces();
    if (peek() == ':' && is_sep(peek(1))) {
      if (!block) fail("a value (a mapping cannot start on the line of its key)");
      if (text.empty() && !q) fail("a key before ':'");
      return mapping(c, depth, std::move(text), line);
    }
    end_of_line();
    return scalar(std::move(text), q, line);
  }

  // The value after "key:" (i_ just past the colon) of a mapping indented `c`.
  YamlNode value(int c, int depth) {
    skip_spaces();
    skip_comment();
    if (eof() || peek() == '\n') {
      skip_blank();
      if (!eof() && col() == c && peek() == '-' && is_sep(peek(1))) {  // "key:\n- a\n- b"
        count(depth);
        return sequence(c, depth);
      }
      return node(c, depth, true);
    }
    return node(c, depth, false);
  }

  YamlNode mapping(int c, int depth, std::string key, int key_line) {
    YamlNode m;
    m.kind = YamlNode::Kind::Map;
    m.line = key_line;
    std::unordered_set<std::string> seen;
    for (;;) {
      ++i_;  // the ':'
      if (!seen.insert(key).second) {
        throw InputError(src_, key_line, 0, "not valid YAML here, expected unique keys in a mapping ('" + key + "' appears twice)");
      }
      YamlNode v = value(c, depth + 1);
      m.keys.push_back(std::move(key));
      m.items.push_back(std::move(v));
      skip_blank();
      if (eof() || col() < c) break;
      if (c == 0 && (at("...") || at("---")) && is_sep(peek(3))) break;
      if (col() > c) fail("a key at column " + std::to_string(c + 1) + " (the indentation of this mapping), or less");
      if (peek() == '-' && is_sep(peek(1))) fail("a key ('key: value'), not a sequence item");
      key_line = line_;
      const char ch = peek();
      refuse_indicator(ch);
      if (ch == '[' || ch == '{' || ch == '!') fail("a key ('key: value')");
      const bool kq = ch == '"' || ch == '\'';
      key = kq ? quoted() : plain(false);
      if (key.empty() && !kq) fail("a key before ':'");
      skip_spaces();
      if (!(peek() == ':' && is_sep(peek(1)))) fail("'key: value' (a ':' after the key)");
    }
    return m;
  }

  YamlNode sequence(int c, int depth) {
    YamlNode s;
    s.kind = YamlNode::Kind::Seq;
    s.line = line_;
    for (;;) {
      ++i_;  // the '-'
      s.items.push_back(node(c, depth + 1, true));
      skip_blank();
      if (eof() || col() < c) break;
      if (col() > c) fail("a sequence item '-' at column " + std::to_string(c + 1) + ", or less");
      if (!(peek() == '-' && is_sep(peek(1)))) break;  // a key of the enclosing mapping at this column
    }
    return s;
  }

  YamlNode flow_item(int depth) {
    skip_blank(true);
    count(depth);
    const int line = line_;
    const char ch = peek();
    if (eof()) fail("a value and the end of the flow collection");
    if (ch == '[' || ch == '{') return flow(depth);
    if (ch == '!') {
      std::string t = tag();
      YamlNode n = flow_item(depth + 1);
      n.tag = std::move(t);
      return n;
    }
    refuse_indicator(ch);
    const bool q = ch == '"' || ch == '\'';
    std::string text = q ? quoted() : plain(true);
    if (!q && text.empty()) fail("a value");
    return scalar(std::move(text), q, line);
  }

  YamlNode flow(int depth) {
    count(depth);
    const char open = peek();
    const char close = open == '[' ? ']' : '}';
    YamlNode n;
    n.kind = open == '[' ? YamlNode::Kind::Seq : YamlNode::Kind::Map;
    n.line = line_;
    ++i_;
    std::unordered_set<std::string> seen;
    for (;;) {
      skip_blank(true);
      if (eof()) fail(std::string("a closing '") + close + "'");
      if (peek() == close) {
        ++i_;
        return n;
      }
      if (open == '[') {
        n.items.push_back(flow_item(depth + 1));
        skip_blank(true);
        if (peek() == ':') fail("a value, not 'key: value', inside [ ]");
      } else {
        YamlNode k = flow_item(depth + 1);
        if (!k.is_scalar()) fail("a scalar key inside { }");
        skip_blank(true);
        if (peek() != ':') fail("':' after a key inside { }");
        ++i_;
        skip_blank(true);
        YamlNode v;
        v.line = line_;
        if (peek() != ',' && peek() != '}') v = flow_item(depth + 1);
        if (!seen.insert(k.text).second) fail("unique keys in a mapping ('" + k.text + "' appears twice)");
        n.keys.push_back(std::move(k.text));
        n.items.push_back(std::move(v));
      }
      skip_blank(true);
      if (peek() == ',') {
        ++i_;
        continue;
      }
      if (eof()) fail(std::string("a closing '") + close + "'");
      if (peek() != close) fail(std::string("',' or '") + close + "'");
    }
  }
};

}  // namespace

const YamlNode* YamlNode::find(const std::string& key) const {
  if (kind != Kind::Map) return nullptr;
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (keys[k] == key) return &items[k];
  return nullptr;
}

bool YamlNode::is_int() const {
  if (kind != Kind::Scalar || quoted) return false;
  std::string_view s = text;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) s.remove_prefix(1);
  if (!is_digits(s)) return false;
  errno = 0;
  (void)std::strtoll(text.c_str(), nullptr, 10);
  return errno != ERANGE;
}

bool YamlNode::is_number() const {
  if (kind != Kind::Scalar || quoted) return false;
  return is_decimal(text) || is_special_real(text, nullptr);
}

long long YamlNode::as_int() const { return std::strtoll(text.c_str(), nullptr, 10); }

double YamlNode::as_number() const {
  double v = 0;
  if (is_special_real(text, &v)) return v;
  return std::strtod(text.c_str(), nullptr);
}

YamlNode parse_yaml(const std::string& text, const std::string& source) { return Parser(text, source).document(); }

}  // namespace kestrel::vision::detail
