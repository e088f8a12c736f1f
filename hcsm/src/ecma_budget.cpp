// Source rewriting for the ECMAScript operation budget: a small ES5 lexer (identifiers, numbers,
// strings, comments, regular expression literals, punctuators) that tracks parentheses to find loop
// conditions and function bodies.
#include "ecma_budget.hpp"

#include <cstdlib>

#include <cctype>
#include <vector>

namespace kestrel::hcsm::detail {
namespace {

// Bytes of a UTF-8 sequence count as identifier characters (a non-ASCII letter in a name).
bool ident_start(char c) {
  auto u = static_cast<unsigned char>(c);
  return std::isalpha(u) || c == '_' || c == '$' || c == '\\' || u >= 0x80;
}
bool ident_char(char c) {
  auto u = static_cast<unsigned char>(c);
  return std::isalnum(u) || c == '_' || c == '$' || c == '\\' || u >= 0x80;
}

/// Keywords after which a '/' starts a regular expression, not a division.
bool regex_after_keyword(std::string_view w) {
  for (std::string_view k : {"return", "typeof", "instanceof", "in", "of", "new", "delete", "void", "throw", "case",
                             "do", "else", "yield"})
    if (w == k) return true;
  return false;
}

enum class Tok { None, Ident, Keyword, Number, String, Regex, Punct };

struct Paren {
  enum Kind { Plain, While, For, Params, Brace } kind = Plain;
  size_t start = 0;  // output position just after '(' (While) or after the first ';' (For)
  int semis = 0;
};

class Rewriter {
 public:
  explicit Rewriter(std::string_view s) : s_(s) { out_.reserve(s.size() + s.size() / 4 + 32); }

  bool run() {
    while (i_ < s_.size()) {
      char c = s_[i_];
      if (std::isspace(static_cast<unsigned char>(c))) {
        out_ += c;
        ++i_;
        continue;
      }
      if (c == '/' && i_ + 1 < s_.size() && s_[i_ + 1] == '/') {
        size_t e = s_.find('\n', i_);
        copy_to(e == std::string_view::npos ? s_.size() : e);
        continue;
      }
      if (c == '/' && i_ + 1 < s_.size() && s_[i_ + 1] == '*') {
        size_t e = s_.find("*/", i_ + 2);
        if (e == std::string_view::npos) return false;
        copy_to(e + 2);
        continue;
      }
      if (c == '"' || c == '\'') {
        before_token(Tok::String);
        size_t j = i_ + 1;
        while (j < s_.size() && s_[j] != c) {
          if (s_[j] == '\\') ++j;
          if (j < s_.size() && s_[j] == '\n') return false;
          ++j;
        }
        if (j >= s_.size()) return false;
        copy_to(j + 1);
        after_token(Tok::String, {});
        continue;
      }
      if (c == '/' && regex_allowed()) {
        before_token(Tok::Regex);
        size_t j = i_ + 1;
        bool cls = false;
        while (j < s_.size() && (cls || s_[j] != '/')) {
          if (s_[j] == '\n') return false;
          if (s_[j] == '\\') ++j;
          else if (s_[j] == '[') cls = true;
          else if (s_[j] == ']') cls = false;
          ++j;
        }
        if (j >= s_.size()) return false;
        ++j;
        while (j < s_.size() && ident_char(s_[j])) ++j;  // flags
        copy_to(j);
        after_token(Tok::Regex, {});
        continue;
      }
      if (ident_start(c)) {
        size_t j = i_;
        while (j < s_.size() && ident_char(s_[j])) ++j;
        std::string_view w = s_.substr(i_, j - i_);
        bool member = last_ == Tok::Punct && last_punct_ == '.';
        bool kw = !member && (w == "while" || w == "for" || w == "function" || regex_after_keyword(w));
        before_token(kw ? Tok::Keyword : Tok::Ident);
        copy_to(j);
        after_token(kw ? Tok::Keyword : Tok::Ident, w);
        continue;
      }
      if (std::isdigit(static_cast<unsigned char>(c)) ||
          (c == '.' && i_ + 1 < s_.size() && std::isdigit(static_cast<unsigned char>(s_[i_ + 1])))) {
        before_token(Tok::Number);
        size_t j = i_;
        while (j < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[j])) || s_[j] == '.' ||
                                 ((s_[j] == '+' || s_[j] == '-') && (s_[j - 1] == 'e' || s_[j - 1] == 'E'))))
          ++j;
        copy_to(j);
        after_token(Tok::Number, {});
        continue;
      }
      punct(c);
    }
    return parens_.empty() && !unbalanced_;
  }

  std::string take() { return std::move(out_); }

 private:
  void copy_to(size_t e) {
    out_.append(s_.data() + i_, e - i_);
    i_ = e;
  }

  bool regex_allowed() const {
    switch (last_) {
      case Tok::None:
      case Tok::Keyword: return true;
      case Tok::Ident:
      case Tok::Number:
      case Tok::String:
      case Tok::Regex: return false;
      case Tok::Punct: return last_punct_ != ')' && last_punct_ != ']';
    }
    return true;
  }

  /// Called before every significant token: inserts a pending function-entry tick.
  void before_token(Tok t) {
    if (body_pending_) {
      if (t == Tok::String && !directive_) {
        directive_ = true;  // maybe a directive ("use strict"): decided by the next token
        directive_pos_ = out_.size();
        return;
      }
      if (directive_) {
        directive_ = false;
        if (t == Tok::Punct && s_[i_] == ';') return;  // it was a directive: the tick goes after ';'
        out_.insert(directive_pos_, tick_stmt());
        body_pending_ = false;
        return;
      }
      out_ += tick_stmt();
      body_pending_ = false;
    }
  }

  void after_token(Tok t, std::string_view word) {
    last_ = t;
    if (t == Tok::Keyword) {
      pending_kw_ = word == "while" ? Paren::While : word == "for" ? Paren::For : word == "function" ? Paren::Params : Paren::Plain;
      fn_name_ok_ = word == "function";
    } else if (t == Tok::Ident && fn_name_ok_) {
      fn_name_ok_ = false;  // function NAME ( ... keeps pending_kw_ = Params
    } else {
      pending_kw_ = Paren::Plain;
      fn_name_ok_ = false;
    }
  }

  static std::string tick_call() { return std::string(kTickFunction) + "()"; }
  static std::string tick_stmt() { return tick_call() + ";"; }

  void punct(char c) {
    before_token(Tok::Punct);
    Paren::Kind kw = pending_kw_;
    pending_kw_ = Paren::Plain;
    fn_name_ok_ = false;
    bool body = expect_body_ && c == '{';
    expect_body_ = false;
    out_ += c;
    ++i_;
    if (c == '(') {
      Paren p;
      p.kind = kw;
      p.start = out_.size();
      parens_.push_back(p);
    } else if (c == ')' && !parens_.empty() && parens_.back().kind != Paren::Brace) {
      Paren p = parens_.back();
      parens_.pop_back();
      if (p.kind == Paren::While) {
        out_.pop_back();
        wrap_condition(p.start, false);
        out_ += ')';
      }
      expect_body_ = p.kind == Paren::Params;
    } else if (c == '{') {
      Paren p;
      p.kind = Paren::Brace;
      parens_.push_back(p);
      body_pending_ = body;
    } else if (c == '}' && !parens_.empty() && parens_.back().kind == Paren::Brace) {
      parens_.pop_back();
    } else if (c == ';' && !parens_.empty() && parens_.back().kind == Paren::For) {
      Paren& p = parens_.back();
      if (++p.semis == 1) {
        p.start = out_.size();
      } else if (p.semis == 2) {
        out_.pop_back();
        wrap_condition(p.start, true);
        out_ += ';';
      }
    } else if (c == ')' || c == '}') {
      unbalanced_ = true;
    }
    last_ = Tok::Punct;
    last_punct_ = c;
  }

  /// out_[start..] is a loop condition: make it `T() && (cond)` (or `T()` when empty).
  void wrap_condition(size_t start, bool may_be_empty) {
    std::string cond = out_.substr(start);
    out_.resize(start);
    bool empty = cond.find_first_not_of(" \t\r\n") == std::string::npos;
    if (empty && may_be_empty) {
      out_ += tick_call();
      out_ += cond;
      return;
    }
    out_ += tick_call() + " && (" + cond;
    if (cond.find("//") != std::string::npos) out_ += '\n';  // a line comment must not swallow ')'
    out_ += ')';
  }

  std::string_view s_;
  size_t i_ = 0;
  std::string out_;
  Tok last_ = Tok::None;
  char last_punct_ = 0;
  Paren::Kind pending_kw_ = Paren::Plain;
  bool fn_name_ok_ = false;
  bool expect_body_ = false;   // after a function's parameter list
  bool body_pending_ = false;  // inside a function body, before its first statement
  bool directive_ = false;
  size_t directive_pos_ = 0;
  std::vector<Paren> parens_;
  bool unbalanced_ = false;
};

}  // namespace

std::string instrument_ecmascript(std::string_view src) {
  Rewriter r(src);
  if (!r.run()) return std::string(src);
  return r.take();
}

// --- the metered allocator --------------------------------------------------------------------
// Each block carries its size in a header (16 bytes, keeping malloc's alignment) so that realloc
// and free can keep heap_bytes exact.
namespace {
constexpr size_t kHeader = 16;
size_t& block_size(void* base) { return *static_cast<size_t*>(base); }
}  // namespace

void* ScriptMeter::alloc(void* udata, size_t size) {
  auto* m = static_cast<ScriptMeter*>(udata);
  if (m->armed) {
    if (m->ticks_left == 0) {
      m->spent = true;
      return nullptr;
    }
    --m->ticks_left;
    if (m->heap_limit && m->heap_bytes + size > m->heap_limit) {
      m->heap_full = true;
      return nullptr;
    }
  }
  void* base = std::malloc(size + kHeader);
  if (!base) return nullptr;
  block_size(base) = size;
  m->heap_bytes += size;
  return static_cast<char*>(base) + kHeader;
}

void* ScriptMeter::realloc(void* udata, void* ptr, size_t size) {
  auto* m = static_cast<ScriptMeter*>(udata);
  if (!ptr) return alloc(udata, size);
  void* base = static_cast<char*>(ptr) - kHeader;
  size_t old = block_size(base);
  if (size > old && m->armed) {
    if (m->ticks_left == 0) {
      m->spent = true;
      return nullptr;
    }
    --m->ticks_left;
    if (m->heap_limit && m->heap_bytes - old + size > m->heap_limit) {
      m->heap_full = true;
      return nullptr;
    }
  }
  void* grown = std::realloc(base, size + kHeader);
  if (!grown) return nullptr;
  block_size(grown) = size;
  m->heap_bytes = m->heap_bytes - old + size;
  return static_cast<char*>(grown) + kHeader;
}

void ScriptMeter::free(void* udata, void* ptr) {
  if (!ptr) return;
  auto* m = static_cast<ScriptMeter*>(udata);
  void* base = static_cast<char*>(ptr) - kHeader;
  m->heap_bytes -= block_size(base);
  std::free(base);
}

}  // namespace kestrel::hcsm::detail

// Duktape's native recursion hook (cmake/duktape/duk_config.h.in): one operation of the budget per
// native call, compiler recursion and regular-expression backtracking step; non-zero once spent.
extern "C" int kestrel_duk_budget_check(void* udata) {
  auto* m = static_cast<kestrel::hcsm::detail::ScriptMeter*>(udata);
  if (!m || !m->armed) return 0;
  if (m->ticks_left == 0) {
    m->spent = true;
    return 1;
  }
  --m->ticks_left;
  return 0;
}
