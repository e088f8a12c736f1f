// Recursive-descent parser for the native expression language, emitting nodes into a Module.
#include "native/compiler.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>

namespace kestrel::hcsm::detail::native {
namespace {

enum class Tok : uint8_t { End, Num, Str, Ident, Op };

struct Token {
  Tok kind = Tok::End;
  std::string text;
  size_t offset = 0;
  Value num;
};

constexpr int kMaxArgs = 8;

struct BuiltinDef {
  const char* name;
  Builtin b;
  int min_args, max_args;
};
constexpr BuiltinDef kBuiltins[] = {
    {"abs", Builtin::Abs, 1, 1},     {"min", Builtin::Min, 1, kMaxArgs},
    {"max", Builtin::Max, 1, kMaxArgs}, {"sqrt", Builtin::Sqrt, 1, 1},
    {"floor", Builtin::Floor, 1, 1}, {"ceil", Builtin::Ceil, 1, 1},
    {"round", Builtin::Round, 1, 1}, {"clamp", Builtin::Clamp, 3, 3},
    {"vec", Builtin::Vec, 1, 4},     {"int", Builtin::Int, 1, 1},
    {"double", Builtin::Double, 1, 1}, {"bool", Builtin::Bool, 1, 1},
    {"str", Builtin::Str, 1, 1},     {"len", Builtin::Len, 1, 1},
    {"is_null", Builtin::IsNull, 1, 1},
};

class Parser {
 public:
  Parser(Module& m, const HostBindings* b, const std::function<int(std::string_view)>& si,
         std::string_view text)
      : m_(m), bindings_(b), state_index_(si), s_(text) {
    advance();
  }

  int parse_expression_only() {
    int n = expr();
    if (tok_.kind != Tok::End) fail(tok_.offset, "unexpected '" + tok_.text + "' after expression");
    return n;
  }

  std::vector<Statement> parse_script() {
    std::vector<Statement> out;
    while (tok_.kind != Tok::End) {
      if (is_op(";")) {
        advance();
        continue;
      }
      Statement st;
      if (tok_.kind == Tok::Ident && peek_is_assign()) {
        size_t off = tok_.offset;
        st.target_slot = m_.find_var(tok_.text);
        if (st.target_slot < 0) fail(off, "unknown variable '" + tok_.text + "' (declare it with <data>)");
        advance();
        advance();  // '='
        st.expr = expr();
      } else {
        size_t off = tok_.offset;
        st.expr = expr();
        Op op = m_.nodes[static_cast<size_t>(st.expr)].op;
        if (op != Op::Call && op != Op::Builtin)
          fail(off, "a statement is 'name = expression' or a function call");
      }
      out.push_back(st);
      if (tok_.kind == Tok::End) break;
      if (!is_op(";")) fail(tok_.offset, "expected ';' between statements, got '" + tok_.text + "'");
      advance();
    }
    return out;
  }

  int parse_location() {
    if (tok_.kind != Tok::Ident) fail(tok_.offset, "expected a variable name");
    int slot = m_.find_var(tok_.text);
    if (slot < 0) fail(tok_.offset, "unknown variable '" + tok_.text + "' (declare it with <data>)");
    advance();
    if (tok_.kind != Tok::End) fail(tok_.offset, "a location is a plain variable name");
    return slot;
  }

 private:
  [[noreturn]] void fail(size_t off, const std::string& msg) { throw CompileError(off, msg); }

  bool is_op(const char* o) const { return tok_.kind == Tok::Op && tok_.text == o; }

  bool peek_is_assign() const {
    size_t p = pos_;
    while (p < s_.size() && std::isspace(static_cast<unsigned char>(s_[p]))) ++p;
    return p < s_.size() && s_[p] == '=' && (p + 1 >= s_.size() || s_[p + 1] != '=');
  }

  void advance() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
    tok_ = Token{};
    tok_.offset = pos_;
    if (pos_ >= s_.size()) return;
    char c = s_[pos_];
    if (std::isdigit(static_cast<unsigned char>(c)) ||
        (c == '.' && pos_ + 1 < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_ + 1])))) {
      size_t start = pos_;
      bool is_float = false;
      while (pos_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '.')) {
        if (s_[pos_] == '.') is_float = true;
        ++pos_;
      }
      if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
        is_float = true;
        ++pos_;
        if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
        while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
      }
      tok_.kind = Tok::Num;
      tok_.text = std::string(s_.substr(start, pos_ - start));
      const char* b = tok_.text.data();
      const char* e = b + tok_.text.size();
      if (is_float) {
        double d = 0;
        auto r = std::from_chars(b, e, d);
        if (r.ec != std::errc() || r.ptr != e) fail(start, "bad number '" + tok_.text + "'");
        tok_.num = Value(d);
      } else {
        int64_t i = 0;
        auto r = std::from_chars(b, e, i);
        if (r.ec != std::errc() || r.ptr != e) fail(start, "bad integer '" + tok_.text + "'");
        tok_.num = Value(i);
      }
      if (pos_ < s_.size() && (std::isalpha(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_'))
        fail(pos_, "unexpected letter after number");
      return;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      size_t start = pos_;
      for (;;) {
        while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_')) ++pos_;
        if (pos_ + 1 < s_.size() && s_[pos_] == '.' &&
            (std::isalpha(static_cast<unsigned char>(s_[pos_ + 1])) || s_[pos_ + 1] == '_')) {
          ++pos_;
          continue;
        }
        break;
      }
      tok_.kind = Tok::Ident;
      tok_.text = std::string(s_.substr(start, pos_ - start));
      return;
    }
    if (c == '\'' || c == '"') {
      size_t start = pos_++;
      std::string out;
      while (pos_ < s_.size() && s_[pos_] != c) {
        if (s_[pos_] == '\\' && pos_ + 1 < s_.size()) {
          char e = s_[++pos_];
          out += e == 'n' ? '\n' : e == 't' ? '\t' : e;
        } else {
          out += s_[pos_];
        }
        ++pos_;
      }
      if (pos_ >= s_.size()) fail(start, "unterminated string");
      ++pos_;
      tok_.kind = Tok::Str;
      tok_.text = std::move(out);
      return;
    }
    static const char* kOps[] = {"&&", "||", "==", "!=", "<=", ">=", "+", "-", "*", "/", "%", "<",
                                 ">", "!", "?", ":", "(", ")", ",", ";", "=", "[", "]", "."};
    for (const char* o : kOps) {
      size_t n = std::strlen(o);
      if (s_.substr(pos_, n) == o) {
        tok_.kind = Tok::Op;
        tok_.text = o;
        pos_ += n;
        return;
      }
    }
    fail(pos_, std::string("unexpected character '") + c + "'");
  }

  int add(Node n) {
    m_.nodes.push_back(std::move(n));
    return static_cast<int>(m_.nodes.size() - 1);
  }

  void expect(const char* o) {
    if (!is_op(o)) fail(tok_.offset, std::string("expected '") + o + "', got '" +
                                         (tok_.kind == Tok::End ? std::string("end of text") : tok_.text) + "'");
    advance();
  }

  int expr() {
    if (++depth_ > 200) fail(tok_.offset, "expression nested too deeply");
    struct Down {
      int& d;
      ~Down() { --d; }
    } down{depth_};
    int c = logic_or();
    if (is_op("?")) {
      advance();
      int a = expr();
      expect(":");
      int b = expr();
      Node n;
      n.op = Op::Cond;
      n.a = c;
      n.b = a;
      n.c = b;
      return add(n);
    }
    return c;
  }

  bool is_word(const char* w) const { return tok_.kind == Tok::Ident && tok_.text == w; }

  int binary(Op op, int a, int b) {
    Node n;
    n.op = op;
    n.a = a;
    n.b = b;
    return add(n);
  }

  int logic_or() {
    int a = logic_and();
    while (is_op("||") || is_word("or")) {
      advance();
      a = binary(Op::Or, a, logic_and());
    }
    return a;
  }
  int logic_and() {
    int a = equality();
    while (is_op("&&") || is_word("and")) {
      advance();
      a = binary(Op::And, a, equality());
    }
    return a;
  }
  int equality() {
    int a = relational();
    for (;;) {
      if (is_op("==")) { advance(); a = binary(Op::Eq, a, relational()); }
      else if (is_op("!=")) { advance(); a = binary(Op::Ne, a, relational()); }
      else return a;
    }
  }
  int relational() {
    int a = additive();
    for (;;) {
      if (is_op("<")) { advance(); a = binary(Op::Lt, a, additive()); }
      else if (is_op("<=")) { advance(); a = binary(Op::Le, a, additive()); }
      else if (is_op(">")) { advance(); a = binary(Op::Gt, a, additive()); }
      else if (is_op(">=")) { advance(); a = binary(Op::Ge, a, additive()); }
      else return a;
    }
  }
  int additive() {
    int a = multiplicative();
    for (;;) {
      if (is_op("+")) { advance(); a = binary(Op::Add, a, multiplicative()); }
      else if (is_op("-")) { advance(); a = binary(Op::Sub, a, multiplicative()); }
      else return a;
    }
  }
  int multiplicative() {
    int a = unary();
    for (;;) {
      if (is_op("*")) { advance(); a = binary(Op::Mul, a, unary()); }
      else if (is_op("/")) { advance(); a = binary(Op::Div, a, unary()); }
      else if (is_op("%")) { advance(); a = binary(Op::Mod, a, unary()); }
      else return a;
    }
  }
  int unary() {
    if (++depth_ > 200) fail(tok_.offset, "expression nested too deeply");
    int r;
    if (is_op("!") || is_word("not")) {
      advance();
      Node n;
      n.op = Op::Not;
      n.a = unary();
      r = add(n);
    } else if (is_op("-")) {
      advance();
      Node n;
      n.op = Op::Neg;
      n.a = unary();
      r = add(n);
    } else if (is_op("+")) {
      advance();
      r = unary();
    } else {
      r = postfix(primary());
    }
    --depth_;
    return r;
  }

  int postfix(int n) {
    while (is_op("[") || is_op(".")) {
      if (is_op(".")) {
        advance();
        if (tok_.kind != Tok::Ident) fail(tok_.offset, "expected a member name after '.'");
        std::string member = tok_.text;
        advance();
        n = member_chain(n, member);
        continue;
      }
      advance();
      int i = expr();
      expect("]");
      Node x;
      x.op = Op::Index;
      x.a = n;
      x.b = i;
      n = add(x);
    }
    return n;
  }

  std::vector<int> call_args() {
    std::vector<int> args;
    expect("(");
    if (!is_op(")")) {
      for (;;) {
        args.push_back(expr());
        if (is_op(",")) {
          advance();
          continue;
        }
        break;
      }
    }
    expect(")");
    if (args.size() > kMaxArgs) fail(tok_.offset, "at most 8 arguments");
    return args;
  }

  int member_chain(int base, std::string_view rest) {
    while (!rest.empty()) {
      size_t dot = rest.find('.');
      std::string_view key = rest.substr(0, dot);
      Node n;
      n.op = Op::Member;
      n.a = base;
      n.k = Value(std::string(key));
      base = add(n);
      rest = dot == std::string_view::npos ? std::string_view{} : rest.substr(dot + 1);
    }
    return base;
  }

  int primary() {
    Token t = tok_;
    if (t.kind == Tok::Num) {
      advance();
      Node n;
      n.k = t.num;
      return add(n);
    }
    if (t.kind == Tok::Str) {
      advance();
      Node n;
      n.k = Value(t.text);
      return add(n);
    }
    if (is_op("(")) {
      advance();
      int e = expr();
      expect(")");
      return e;
    }
    if (t.kind != Tok::Ident)
      fail(t.offset, t.kind == Tok::End ? "unexpected end of expression" : "unexpected '" + t.text + "'");
    advance();
    const std::string& name = t.text;
    if (name == "true" || name == "false") {
      Node n;
      n.k = Value(name == "true");
      return add(n);
    }
    if (name == "null") return add(Node{});
    if (is_op("(")) return call(t);
    if (bindings_) {
      auto it = bindings_->signals().find(name);
      if (it != bindings_->signals().end()) {
        Node n;
        std::visit([&](auto p) {
          using P = decltype(p);
          n.ptr = p;
          if constexpr (std::is_same_v<P, const double*>) n.op = Op::SignalD;
          else if constexpr (std::is_same_v<P, const bool*>) n.op = Op::SignalB;
          else n.op = Op::SignalI;
        }, it->second);
        return add(n);
      }
    }
    std::string_view nv = name;
    if (nv == "_sessionid") { Node n; n.op = Op::SessionId; return add(n); }
    if (nv == "_name") { Node n; n.op = Op::ChartName; return add(n); }
    if (nv == "_event" || nv.substr(0, 7) == "_event.") {
      if (nv == "_event") fail(t.offset, "use a field of _event (name, type, sendid, origin, origintype, invokeid, data)");
      std::string_view rest = nv.substr(7);
      size_t dot = rest.find('.');
      std::string_view field = rest.substr(0, dot);
      static const std::pair<const char*, EventField> kFields[] = {
          {"name", EventField::Name}, {"type", EventField::Type}, {"sendid", EventField::SendId},
          {"origin", EventField::Origin}, {"origintype", EventField::OriginType},
          {"invokeid", EventField::InvokeId}, {"data", EventField::Data}};
      for (auto& [fname, f] : kFields) {
        if (field == fname) {
          Node n;
          n.op = Op::EventField;
          n.sub = static_cast<uint8_t>(f);
          int base = add(n);
          if (dot == std::string_view::npos) return base;
          if (f != EventField::Data) fail(t.offset, "only _event.data has members");
          return member_chain(base, rest.substr(dot + 1));
        }
      }
      fail(t.offset + 7, "unknown event field '" + std::string(field) + "'");
    }
    // Longest dotted prefix that is a variable; the rest is member access.
    for (size_t end = name.size();;) {
      std::string_view prefix = nv.substr(0, end);
      int slot = m_.find_var(prefix);
      if (slot >= 0) {
        Node n;
        n.op = Op::Var;
        n.index = slot;
        int base = add(n);
        return end == name.size() ? base : member_chain(base, nv.substr(end + 1));
      }
      size_t dot = prefix.rfind('.');
      if (dot == std::string_view::npos) break;
      end = dot;
    }
    fail(t.offset, "unknown name '" + name + "' (not a <data> id or a host signal)");
  }

  int call(const Token& t) {
    const std::string& name = t.text;
    if (name == "In") {
      expect("(");
      if (tok_.kind != Tok::Str) fail(tok_.offset, "In() takes a quoted state id");
      int idx = state_index_(tok_.text);
      if (idx < 0) fail(tok_.offset, "In(): no state '" + tok_.text + "'");
      advance();
      expect(")");
      Node n;
      n.op = Op::In;
      n.index = idx;
      return add(n);
    }
    int fn = -1;
    if (bindings_) {
      auto it = bindings_->functions().find(name);
      if (it != bindings_->functions().end()) {
        for (size_t i = 0; i < m_.function_names.size(); ++i)
          if (m_.function_names[i] == name) fn = static_cast<int>(i);
        if (fn < 0) {
          m_.function_names.push_back(name);
          m_.functions.push_back(it->second);
          fn = static_cast<int>(m_.functions.size() - 1);
        }
      }
    }
    const BuiltinDef* bi = nullptr;
    if (fn < 0) {
      for (const auto& b : kBuiltins)
        if (name == b.name) bi = &b;
      if (!bi) fail(t.offset, "unknown function '" + name + "' (not a host function or builtin)");
    }
    std::vector<int> args = call_args();
    if (fn >= 0) {
      int arity = bindings_->arity(name);
      if (arity >= 0 && static_cast<int>(args.size()) != arity)
        fail(t.offset, name + "() takes " + std::to_string(arity) + " argument" + (arity == 1 ? "" : "s") + ", not " +
                           std::to_string(args.size()));
    }
    if (bi && (static_cast<int>(args.size()) < bi->min_args || static_cast<int>(args.size()) > bi->max_args))
      fail(t.offset, name + "() takes " + std::to_string(bi->min_args) +
                         (bi->max_args != bi->min_args ? ".." + std::to_string(bi->max_args) : "") +
                         " arguments");
    Node n;
    n.op = bi ? Op::Builtin : Op::Call;
    if (bi) n.sub = static_cast<uint8_t>(bi->b);
    n.index = fn;
    n.first_arg = static_cast<int>(m_.args.size());
    n.nargs = static_cast<int>(args.size());
    m_.args.insert(m_.args.end(), args.begin(), args.end());
    return add(n);
  }

  Module& m_;
  const HostBindings* bindings_;
  const std::function<int(std::string_view)>& state_index_;
  std::string_view s_;
  size_t pos_ = 0;
  Token tok_;
  int depth_ = 0;
};

}  // namespace

int Compiler::expression(std::string_view text) {
  Parser p(m_, bindings_, state_index_, text);
  m_.exprs.push_back(p.parse_expression_only());
  return static_cast<int>(m_.exprs.size() - 1);
}

int Compiler::script(std::string_view text) {
  Parser p(m_, bindings_, state_index_, text);
  m_.scripts.push_back(p.parse_script());
  return static_cast<int>(m_.scripts.size() - 1);
}

int Compiler::location(std::string_view text) {
  Parser p(m_, bindings_, state_index_, text);
  return p.parse_location();
}

}  // namespace kestrel::hcsm::detail::native
