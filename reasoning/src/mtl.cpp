// Metric temporal logic: parser, past-operator evaluation from bounded history, and progression of
// the future part (Bacchus & Kabanza style, with intervals rebased by the time between samples).
#include "kestrel/reasoning/mtl.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <deque>
#include <cctype>
#include <limits>
#include <optional>
#include <unordered_map>

namespace kestrel::reasoning {
namespace mtl_detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class CmpOp : std::uint8_t { kLt, kLe, kGt, kGe, kEq, kNe };

struct Term {
  enum class Kind : std::uint8_t { kNumber, kSignal, kAbs } kind = Kind::kNumber;
  double number = 0;
  int slot = -1;
  double eval(std::span<const double> v) const {
    switch (kind) {
      case Kind::kNumber: return number;
      case Kind::kSignal: return v[static_cast<std::size_t>(slot)];
      case Kind::kAbs: return std::fabs(v[static_cast<std::size_t>(slot)]);
    }
    return 0;
  }
};

// Past (state) nodes: evaluated bottom-up at every sample into a value array.
struct PastNode {
  enum class Kind : std::uint8_t { kConst, kSignal, kCmp, kNot, kAnd, kOr, kOnce, kHist, kSince } kind;
  bool value = false;
  Term lhs, rhs;
  CmpOp op = CmpOp::kLt;
  int x = -1, y = -1;  // child node indices (earlier in the array)
  double a = 0, b = kInf;
};

// Future (progressed) obligations: immutable trees, shared.
struct F;
using FPtr = std::shared_ptr<const F>;
struct F {
  enum class Kind : std::uint8_t { kTrue, kFalse, kLeaf, kNot, kAnd, kOr, kAlways, kEventually, kUntil } kind;
  int leaf = -1;          // past node index for kLeaf
  double a = 0, b = kInf;  // interval relative to the last progressed sample
  std::vector<FPtr> kids;  // kNot:1, kAnd/kOr:n, kAlways/kEventually:1 (the fresh sub-formula), kUntil:2
  std::size_t hash = 0;    // structural (seal()): unequal hashes mean unequal obligations
};

// Sets f's structural hash from its fields and its children's hashes.
void seal(F& f) {
  std::size_t h = static_cast<std::size_t>(f.kind) * 0x9e3779b97f4a7c15ull ^ static_cast<std::size_t>(f.leaf + 1);
  auto mix = [&](std::size_t v) { h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2); };
  mix(std::hash<double>()(f.a));
  mix(std::hash<double>()(f.b));
  for (const auto& k : f.kids) mix(k->hash);
  f.hash = h;
}
FPtr sealed(F f) {
  seal(f);
  return std::make_shared<const F>(std::move(f));
}

struct Compiled {
  std::string text;
  std::vector<PastNode> past;
  FPtr root;
};

const FPtr& f_true() {
  static const FPtr t = sealed(F{F::Kind::kTrue, -1, 0, kInf, {}});
  return t;
}
const FPtr& f_false() {
  static const FPtr f = sealed(F{F::Kind::kFalse, -1, 0, kInf, {}});
  return f;
}

// ---------------------------------------------------------------------------------------------- parser
struct Ast {
  enum class Kind : std::uint8_t {
    kConst, kSignal, kCmp, kNot, kAnd, kOr, kAlways, kEventually, kHist, kOnce, kUntil, kSince
  } kind;
  bool value = false;
  Term lhs, rhs;
  CmpOp op = CmpOp::kLt;
  double a = 0, b = kInf;
  std::unique_ptr<Ast> x, y;
  int col = 1;
  int depth = 1;         // of the tree below and including this node
  int future_depth = 0;  // future operators (always, eventually, until) nested here, this one included
  bool has_future() const {
    if (kind == Kind::kAlways || kind == Kind::kEventually || kind == Kind::kUntil) return true;
    return (x && x->has_future()) || (y && y->has_future());
  }
};
using AstPtr = std::unique_ptr<Ast>;

class Parser {
 public:
  Parser(std::string_view s, const std::vector<std::string>& signals) : s_(s), signals_(signals) {}

  AstPtr parse() {
    if (s_.size() > kMaxFormulaBytes)
      throw MtlParseError("col " + std::to_string(kMaxFormulaBytes + 1) + ": a formula of at most " +
                              std::to_string(kMaxFormulaBytes) + " characters",
                          static_cast<int>(kMaxFormulaBytes + 1));
    auto f = implication();
    skip();
    if (i_ < s_.size()) fail("unexpected '" + std::string(1, s_[i_]) + "' after the formula");
    return f;
  }

 private:
  [[noreturn]] void fail(const std::string& msg) const {
    throw MtlParseError("col " + std::to_string(i_ + 1) + ": " + msg, static_cast<int>(i_ + 1));
  }
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  bool eat(std::string_view tok) {
    skip();
    if (s_.substr(i_, tok.size()) != tok) return false;
    bool word = std::isalpha(static_cast<unsigned char>(tok[0])) != 0;
    if (word && i_ + tok.size() < s_.size() && is_ident(s_[i_ + tok.size()])) return false;
    i_ += tok.size();
    return true;
  }
  static bool is_ident(char c) {
    return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_' || c == '.';
  }
  AstPtr node(Ast::Kind k) {
    auto a = std::make_unique<Ast>();
    a->kind = k;
    a->col = static_cast<int>(i_ + 1);
    return a;
  }
  // A node's depth from its children's; a tree deeper than kMaxFormulaDepth is refused where it
  // grows past the limit (every later pass over the tree recurses to its depth).
  // Future operators nested kMaxFutureNesting deep are refused too: each level multiplies the work of
  // progressing the windows at every sample.
  AstPtr sized(AstPtr n) {
    n->depth = 1 + std::max(n->x ? n->x->depth : 0, n->y ? n->y->depth : 0);
    const bool future = n->kind == Ast::Kind::kAlways || n->kind == Ast::Kind::kEventually || n->kind == Ast::Kind::kUntil;
    n->future_depth = (future ? 1 : 0) + std::max(n->x ? n->x->future_depth : 0, n->y ? n->y->future_depth : 0);
    if (n->depth > kMaxFormulaDepth) too_deep(static_cast<std::size_t>(n->col));
    if (n->future_depth > kMaxFutureNesting)
      fail_at(static_cast<std::size_t>(n->col), "at most " + std::to_string(kMaxFutureNesting) +
                                                    " future operators (always, eventually, until) nested in one another");
    return n;
  }
  [[noreturn]] void fail_at(std::size_t col, const std::string& msg) const {
    throw MtlParseError("col " + std::to_string(col) + ": " + msg, static_cast<int>(col));
  }
  [[noreturn]] void too_deep(std::size_t col) const {
    fail_at(col, "a formula nested at most " + std::to_string(kMaxFormulaDepth) + " levels deep");
  }
  // Guards the parser's own recursion, one level per unary operator, parenthesis or right-nested
  // binary operator.
  struct Nesting {
    Parser& p;
    explicit Nesting(Parser& parser) : p(parser) {
      if (++p.nesting_ > kMaxFormulaDepth) p.too_deep(p.i_ + 1);
    }
    ~Nesting() { --p.nesting_; }
  };
  AstPtr binary_node(Ast::Kind k, AstPtr l, AstPtr r) {
    auto n = node(k);
    n->x = std::move(l);
    n->y = std::move(r);
    return sized(std::move(n));
  }
  AstPtr implication() {
    auto l = disjunction();
    if (eat("->")) {
      Nesting guard(*this);
      auto r = implication();
      auto nl = node(Ast::Kind::kNot);
      nl->x = std::move(l);
      nl = sized(std::move(nl));
      return binary_node(Ast::Kind::kOr, std::move(nl), std::move(r));
    }
    return l;
  }
  AstPtr disjunction() {
    auto l = conjunction();
    while (eat("||")) l = binary_node(Ast::Kind::kOr, std::move(l), conjunction());
    return l;
  }
  AstPtr conjunction() {
    auto l = binary();
    while (eat("&&")) l = binary_node(Ast::Kind::kAnd, std::move(l), binary());
    return l;
  }
  AstPtr binary() {
    auto l = unary();
    for (auto [word, kind] : {std::pair{"until", Ast::Kind::kUntil}, std::pair{"since", Ast::Kind::kSince}}) {
      if (eat(word)) {
        Nesting guard(*this);
        auto n = node(kind);
        interval(*n);
        n->x = std::move(l);
        n->y = binary();
        return sized(std::move(n));
      }
    }
    return l;
  }
  void interval(Ast& n) {
    skip();
    if (!eat("[")) return;
    n.a = number();
    if (!eat(",")) fail("expected ',' in interval");
    skip();
    if (eat("inf")) n.b = kInf;
    else n.b = number();
    if (!eat("]")) fail("expected ']' closing the interval");
    if (!(n.a >= 0) || !(n.b >= n.a)) fail("interval needs 0 <= lower <= upper");
  }
  double number() {
    skip();
    double d = 0;
    const char* b = s_.data() + i_;
    auto [p, ec] = std::from_chars(b, s_.data() + s_.size(), d);
    if (ec != std::errc() || !std::isfinite(d)) fail("expected a number");
    i_ += static_cast<std::size_t>(p - b);
    return d;
  }
  AstPtr unary() {
    Nesting guard(*this);
    skip();
    if (eat("!")) {
      auto n = node(Ast::Kind::kNot);
      n->x = unary();
      return sized(std::move(n));
    }
    static constexpr std::pair<const char*, Ast::Kind> kOps[] = {{"always", Ast::Kind::kAlways},
                                                                 {"eventually", Ast::Kind::kEventually},
                                                                 {"historically", Ast::Kind::kHist},
                                                                 {"once", Ast::Kind::kOnce}};
    for (auto [word, kind] : kOps) {
      if (eat(word)) {
        auto n = node(kind);
        interval(*n);
        n->x = unary();
        // always always X is always X, eventually eventually X is eventually X (both untimed: exact in
        // the pointwise semantics). Nested, they would be progressed level by level at every sample.
        if ((kind == Ast::Kind::kAlways || kind == Ast::Kind::kEventually) && n->x->kind == kind && n->a == 0 &&
            n->b == kInf && n->x->a == 0 && n->x->b == kInf)
          return std::move(n->x);
        return sized(std::move(n));
      }
    }
    return primary();
  }
  AstPtr primary() {
    skip();
    if (eat("(")) {
      auto f = implication();
      if (!eat(")")) fail("expected ')'");
      return f;
    }
    for (bool value : {true, false}) {
      if (eat(value ? "true" : "false")) {
        auto n = node(Ast::Kind::kConst);
        n->value = value;
        return n;
      }
    }
    auto col = i_;
    Term l = term();
    std::optional<CmpOp> op;
    static constexpr std::pair<const char*, CmpOp> kCmp[] = {{"<=", CmpOp::kLe}, {">=", CmpOp::kGe},
                                                             {"==", CmpOp::kEq}, {"!=", CmpOp::kNe},
                                                             {"<", CmpOp::kLt},  {">", CmpOp::kGt}};
    for (auto [tok, o] : kCmp) {
      if (eat(tok)) {
        op = o;
        break;
      }
    }
    if (!op) {
      if (l.kind != Term::Kind::kSignal) {
        i_ = col;
        fail("expected a signal, a comparison, '(' or a temporal operator");
      }
      auto n = node(Ast::Kind::kSignal);
      n->lhs = l;
      return n;
    }
    auto n = node(Ast::Kind::kCmp);
    n->lhs = l;
    n->op = *op;
    n->rhs = term();
    return n;
  }
  Term term() {
    skip();
    Term t;
    if (i_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[i_])) || s_[i_] == '-' || s_[i_] == '.')) {
      t.number = number();
      return t;
    }
    bool abs = eat("abs");
    if (abs && !eat("(")) fail("expected '(' after abs");
    skip();
    auto start = i_;
    while (i_ < s_.size() && is_ident(s_[i_])) ++i_;
    if (start == i_) fail("expected a signal name or a number");
    std::string name(s_.substr(start, i_ - start));
    auto it = std::find(signals_.begin(), signals_.end(), name);
    if (it == signals_.end()) {
      i_ = start;
      std::string known;
      for (const auto& s : signals_) known += (known.empty() ? "" : ", ") + s;
      fail("unknown signal '" + name + "' (known: " + known + ")");
    }
    t.kind = abs ? Term::Kind::kAbs : Term::Kind::kSignal;
    t.slot = static_cast<int>(it - signals_.begin());
    if (abs && !eat(")")) fail("expected ')' after abs(signal");
    return t;
  }

  std::string_view s_;
  const std::vector<std::string>& signals_;
  std::size_t i_ = 0;
  int nesting_ = 0;
};

// --------------------------------------------------------------------------------------------- compile
int compile_past(const Ast& a, std::vector<PastNode>& out) {
  PastNode n{};
  switch (a.kind) {
    case Ast::Kind::kConst: n.kind = PastNode::Kind::kConst; n.value = a.value; break;
    case Ast::Kind::kSignal: n.kind = PastNode::Kind::kSignal; n.lhs = a.lhs; break;
    case Ast::Kind::kCmp: n.kind = PastNode::Kind::kCmp; n.lhs = a.lhs; n.rhs = a.rhs; n.op = a.op; break;
    case Ast::Kind::kNot: n.kind = PastNode::Kind::kNot; n.x = compile_past(*a.x, out); break;
    case Ast::Kind::kAnd:
    case Ast::Kind::kOr:
      n.kind = a.kind == Ast::Kind::kAnd ? PastNode::Kind::kAnd : PastNode::Kind::kOr;
      n.x = compile_past(*a.x, out);
      n.y = compile_past(*a.y, out);
      break;
    case Ast::Kind::kOnce:
    case Ast::Kind::kHist:
      n.kind = a.kind == Ast::Kind::kOnce ? PastNode::Kind::kOnce : PastNode::Kind::kHist;
      n.x = compile_past(*a.x, out);
      n.a = a.a;
      n.b = a.b;
      break;
    case Ast::Kind::kSince:
      n.kind = PastNode::Kind::kSince;
      n.x = compile_past(*a.x, out);
      n.y = compile_past(*a.y, out);
      n.a = a.a;
      n.b = a.b;
      break;
    default:
      throw MtlParseError("col " + std::to_string(a.col) +
                              ": a past operator (historically, once, since) may not contain a future "
                              "operator (always, eventually, until)",
                          a.col);
  }
  out.push_back(n);
  return static_cast<int>(out.size() - 1);
}

FPtr compile_future(const Ast& a, std::vector<PastNode>& past) {
  if (!a.has_future()) {
    auto f = std::make_shared<F>();
    f->kind = F::Kind::kLeaf;
    f->leaf = compile_past(a, past);
    seal(*f);
    return f;
  }
  auto f = std::make_shared<F>();
  f->a = a.a;
  f->b = a.b;
  switch (a.kind) {
    case Ast::Kind::kNot: f->kind = F::Kind::kNot; f->kids = {compile_future(*a.x, past)}; break;
    case Ast::Kind::kAnd: f->kind = F::Kind::kAnd; f->kids = {compile_future(*a.x, past), compile_future(*a.y, past)}; break;
    case Ast::Kind::kOr: f->kind = F::Kind::kOr; f->kids = {compile_future(*a.x, past), compile_future(*a.y, past)}; break;
    case Ast::Kind::kAlways: f->kind = F::Kind::kAlways; f->kids = {compile_future(*a.x, past)}; break;
    case Ast::Kind::kEventually: f->kind = F::Kind::kEventually; f->kids = {compile_future(*a.x, past)}; break;
    case Ast::Kind::kUntil: f->kind = F::Kind::kUntil; f->kids = {compile_future(*a.x, past), compile_future(*a.y, past)}; break;
    default:
      throw MtlParseError("col " + std::to_string(a.col) +
                              ": a past operator (historically, once, since) may not contain a future "
                              "operator (always, eventually, until)",
                          a.col);
  }
  seal(*f);
  return f;
}

// ----------------------------------------------------------------------------------------- progression
FPtr make(F::Kind k, double a, double b, std::vector<FPtr> kids) {
  auto f = std::make_shared<F>();
  f->kind = k;
  f->a = a;
  f->b = b;
  f->kids = std::move(kids);
  seal(*f);
  return f;
}

FPtr negate(const FPtr& x) {
  if (x->kind == F::Kind::kTrue) return f_false();
  if (x->kind == F::Kind::kFalse) return f_true();
  if (x->kind == F::Kind::kNot) return x->kids[0];
  return make(F::Kind::kNot, 0, kInf, {x});
}

// Structural equality (pointer-equal subtrees short-cut). Progression rebuilds nodes, so equal
// obligations are often distinct objects; comparing by pointer only let nested negated windows
// (e.g. !eventually !eventually p) grow without bound, one copy per sample (found by the fuzzer).
bool same(const FPtr& x, const FPtr& y) {
  if (x == y) return true;
  if (x->hash != y->hash) return false;
  if (x->kind != y->kind || x->leaf != y->leaf || x->a != y->a || x->b != y->b || x->kids.size() != y->kids.size())
    return false;
  for (std::size_t i = 0; i < x->kids.size(); ++i)
    if (!same(x->kids[i], y->kids[i])) return false;
  return true;
}

// n-ary and/or with flattening and subsumption of same-operand windows (keeps obligations small). Once
// the result has kIndexFrom items, they are found by hash (a conjunction of many windows, as nested
// windows progress to, would otherwise compare every item with every other).
FPtr combine(F::Kind k, std::vector<FPtr> in) {
  constexpr std::size_t kIndexFrom = 8;
  const bool is_and = k == F::Kind::kAnd;
  const F::Kind absorbing = is_and ? F::Kind::kFalse : F::Kind::kTrue;
  const F::Kind neutral = is_and ? F::Kind::kTrue : F::Kind::kFalse;
  std::vector<FPtr> out;
  out.reserve(in.size());
  auto window_key = [](const F& x) {
    return (static_cast<std::size_t>(x.kind) * 0x9e3779b97f4a7c15ull) ^ std::hash<double>()(x.a) ^ (x.kids[0]->hash << 1);
  };
  auto is_window = [](const F& x) { return x.kind == F::Kind::kAlways || x.kind == F::Kind::kEventually; };
  std::unordered_multimap<std::size_t, std::size_t> by_window, by_hash;  // item index by key, once indexed
  bool indexed = false;
  auto index = [&](std::size_t i) {
    by_hash.emplace(out[i]->hash, i);
    if (is_window(*out[i])) by_window.emplace(window_key(*out[i]), i);
  };
  auto push = [&](const FPtr& x) {
    out.push_back(x);
    if (indexed) {
      index(out.size() - 1);
    } else if (out.size() >= kIndexFrom) {
      indexed = true;
      for (std::size_t i = 0; i < out.size(); ++i) index(i);
    }
  };
  auto merge_window = [&](std::size_t i, const FPtr& x) {
    // and: always -> wider window, eventually -> narrower; or: the opposite.
    FPtr& o = out[i];
    bool keep_wider = (x->kind == F::Kind::kAlways) == is_and;
    double b = keep_wider ? std::max(o->b, x->b) : std::min(o->b, x->b);
    if (b == o->b) return;
    if (indexed) {
      auto [lo, hi] = by_hash.equal_range(o->hash);
      for (auto it = lo; it != hi; ++it)
        if (it->second == i) {
          by_hash.erase(it);
          break;
        }
    }
    o = make(o->kind, o->a, b, o->kids);
    if (indexed) by_hash.emplace(o->hash, i);  // (the window key does not change with b)
  };
  auto add = [&](const FPtr& x, auto& self) -> bool {
    if (x->kind == absorbing) return false;
    if (x->kind == neutral) return true;
    if (x->kind == k) {
      for (const auto& c : x->kids)
        if (!self(c, self)) return false;
      return true;
    }
    if (is_window(*x)) {
      auto matches = [&](const FPtr& o) { return o->kind == x->kind && o->a == x->a && same(o->kids[0], x->kids[0]); };
      if (indexed) {
        auto [lo, hi] = by_window.equal_range(window_key(*x));
        for (auto it = lo; it != hi; ++it)
          if (matches(out[it->second])) {
            merge_window(it->second, x);
            return true;
          }
      } else {
        for (std::size_t i = 0; i < out.size(); ++i)
          if (matches(out[i])) {
            merge_window(i, x);
            return true;
          }
      }
    }
    if (indexed) {
      auto [lo, hi] = by_hash.equal_range(x->hash);
      for (auto it = lo; it != hi; ++it)
        if (same(out[it->second], x)) return true;
    } else {
      for (const auto& o : out)
        if (same(o, x)) return true;
    }
    push(x);
    return true;
  };
  for (const auto& x : in)
    if (!add(x, add)) return is_and ? f_false() : f_true();
  if (out.empty()) return is_and ? f_true() : f_false();
  if (out.size() == 1) return out[0];
  return make(k, 0, kInf, std::move(out));
}

// One sample's progression of an obligation. Sub-obligations are shared (a window's fresh sub-formula
// is the same object in every copy of the window), so each is progressed once per sample: `memo` maps
// a node to its progressed form. Without it, nested windows (always[0,10] always[0,10] ... p) were
// re-expanded level by level at every sample, and their cost grew with the fourth power of the depth.
// (The key includes dt: a window's fresh sub-formula is progressed at dt 0, the obligation at the time
// since the last sample.)
struct MemoKey {
  const F* f;
  double dt;
  bool operator==(const MemoKey&) const = default;
};
struct MemoHash {
  std::size_t operator()(const MemoKey& k) const {
    return std::hash<const F*>()(k.f) ^ (std::hash<double>()(k.dt) * 0x9e3779b97f4a7c15ull);
  }
};
using Memo = std::unordered_map<MemoKey, FPtr, MemoHash>;
FPtr progress_node(const FPtr& f, double dt, const std::vector<std::uint8_t>& vals, Memo& memo);

FPtr progress(const FPtr& f, double dt, const std::vector<std::uint8_t>& vals, Memo& memo) {
  if (f->kind == F::Kind::kTrue || f->kind == F::Kind::kFalse) return f;
  auto [it, fresh] = memo.try_emplace(MemoKey{f.get(), dt});
  if (fresh) it->second = progress_node(f, dt, vals, memo);
  return it->second;
}

FPtr progress_node(const FPtr& f, double dt, const std::vector<std::uint8_t>& vals, Memo& memo) {
  switch (f->kind) {
    case F::Kind::kTrue:
    case F::Kind::kFalse: return f;
    case F::Kind::kLeaf: return vals[static_cast<std::size_t>(f->leaf)] ? f_true() : f_false();
    case F::Kind::kNot: return negate(progress(f->kids[0], dt, vals, memo));
    case F::Kind::kAnd:
    case F::Kind::kOr: {
      std::vector<FPtr> kids;
      kids.reserve(f->kids.size());
      for (const auto& c : f->kids) kids.push_back(progress(c, dt, vals, memo));
      return combine(f->kind, std::move(kids));
    }
    case F::Kind::kAlways:
    case F::Kind::kEventually: {
      const bool always = f->kind == F::Kind::kAlways;
      double a = f->a - dt, b = f->b - dt;
      if (b < 0) return always ? f_true() : f_false();
      FPtr cur = a <= 0 ? progress(f->kids[0], 0, vals, memo) : (always ? f_true() : f_false());
      FPtr rest = make(f->kind, std::max(a, 0.0), b, f->kids);
      return combine(always ? F::Kind::kAnd : F::Kind::kOr, {cur, rest});
    }
    case F::Kind::kUntil: {
      double a = f->a - dt, b = f->b - dt;
      if (b < 0) return f_false();
      FPtr r = a <= 0 ? progress(f->kids[1], 0, vals, memo) : f_false();
      if (r->kind == F::Kind::kTrue) return r;
      FPtr l = progress(f->kids[0], 0, vals, memo);
      FPtr rest = make(F::Kind::kUntil, std::max(a, 0.0), b, f->kids);
      return combine(F::Kind::kOr, {r, combine(F::Kind::kAnd, {l, rest})});
    }
  }
  return f;
}

std::size_t count_nodes(const F& f) {
  std::size_t n = 1;
  if (f.kind == F::Kind::kAlways || f.kind == F::Kind::kEventually || f.kind == F::Kind::kUntil) return n;
  for (const auto& c : f.kids) n += count_nodes(*c);
  return n;
}

}  // namespace mtl_detail

using namespace mtl_detail;

MtlFormula MtlFormula::parse(std::string_view text, const std::vector<std::string>& signals) {
  Parser p(text, signals);
  auto ast = p.parse();
  auto c = std::make_shared<Compiled>();
  c->text = std::string(text);
  c->root = compile_future(*ast, c->past);
  MtlFormula f;
  f.c_ = std::move(c);
  return f;
}

const std::string& MtlFormula::text() const { return c_->text; }

struct MtlMonitor::State {
  FPtr obligation;
  std::vector<std::uint8_t> vals;
  std::vector<std::deque<double>> hist;  // per past node: witness times (once/hist/since)
  double last_t = -kInf;
  bool started = false;
};

MtlMonitor::MtlMonitor(MtlFormula formula)
    : f_(std::move(formula)), st_(std::make_unique<State>()), verdict_t_s_(std::nan("")) {
  st_->obligation = f_.c_->root;
  st_->vals.assign(f_.c_->past.size(), 0);
  st_->hist.resize(f_.c_->past.size());
}
MtlMonitor::~MtlMonitor() = default;
MtlMonitor::MtlMonitor(MtlMonitor&&) noexcept = default;
MtlMonitor& MtlMonitor::operator=(MtlMonitor&&) noexcept = default;

namespace {

bool compare(double l, CmpOp op, double r) {
  switch (op) {
    case CmpOp::kLt: return l < r;
    case CmpOp::kLe: return l <= r;
    case CmpOp::kGt: return l > r;
    case CmpOp::kGe: return l >= r;
    case CmpOp::kEq: return l == r;
    case CmpOp::kNe: return l != r;
  }
  return false;
}

// once[a,b] over witness times: keeps only what the window needs (latest when a == 0, earliest when
// b == inf, otherwise the times inside the window).
bool window_witness(std::deque<double>& w, double t, bool now_true, double a, double b) {
  if (now_true) {
    if (a == 0) w.clear();
    if (!(b == kInf && !w.empty())) w.push_back(t);
  }
  while (!w.empty() && w.front() < t - b) w.pop_front();
  return !w.empty() && w.front() <= t - a;
}

}  // namespace

Verdict MtlMonitor::step(double t_s, std::span<const double> values) {
  State& s = *st_;
  if (s.started && t_s < s.last_t) {
    ++out_of_order_;
    return verdict_;
  }
  const auto& past = f_.c_->past;
  for (std::size_t i = 0; i < past.size(); ++i) {
    const PastNode& n = past[i];
    auto v = [&](int k) { return s.vals[static_cast<std::size_t>(k)] != 0; };
    bool r = false;
    switch (n.kind) {
      case PastNode::Kind::kConst: r = n.value; break;
      case PastNode::Kind::kSignal: r = n.lhs.eval(values) != 0; break;
      case PastNode::Kind::kCmp: r = compare(n.lhs.eval(values), n.op, n.rhs.eval(values)); break;
      case PastNode::Kind::kNot: r = !v(n.x); break;
      case PastNode::Kind::kAnd: r = v(n.x) && v(n.y); break;
      case PastNode::Kind::kOr: r = v(n.x) || v(n.y); break;
      case PastNode::Kind::kOnce: r = window_witness(s.hist[i], t_s, v(n.x), n.a, n.b); break;
      case PastNode::Kind::kHist: r = !window_witness(s.hist[i], t_s, !v(n.x), n.a, n.b); break;
      case PastNode::Kind::kSince: {
        auto& w = s.hist[i];
        if (!v(n.x)) w.clear();
        if (v(n.y)) {
          if (n.a == 0) w.clear();
          if (!(n.b == kInf && !w.empty())) w.push_back(t_s);
        }
        while (!w.empty() && w.front() < t_s - n.b) w.pop_front();
        r = !w.empty() && w.front() <= t_s - n.a;
        break;
      }
    }
    s.vals[i] = r ? 1 : 0;
  }
  double dt = s.started ? t_s - s.last_t : 0;
  s.started = true;
  s.last_t = t_s;
  if (verdict_ != Verdict::kPending) return verdict_;
  Memo memo;
  s.obligation = progress(s.obligation, dt, s.vals, memo);
  if (s.obligation->kind == F::Kind::kTrue) verdict_ = Verdict::kSatisfied;
  if (s.obligation->kind == F::Kind::kFalse) verdict_ = Verdict::kViolated;
  if (verdict_ != Verdict::kPending) verdict_t_s_ = t_s;
  return verdict_;
}

void MtlMonitor::reset(bool clear_history) {
  st_->obligation = f_.c_->root;
  verdict_ = Verdict::kPending;
  verdict_t_s_ = std::nan("");
  if (clear_history) {
    for (auto& h : st_->hist) h.clear();
    st_->started = false;
  }
}

std::size_t MtlMonitor::obligation_size() const { return count_nodes(*st_->obligation); }

void MtlRuleSet::add(std::string name, std::string_view formula, bool rearm) {
  rules_.push_back(Rule{std::move(name), MtlMonitor(MtlFormula::parse(formula, signals_)), rearm});
}

void MtlRuleSet::step(double t_s, std::span<const double> values, std::vector<MtlViolation>& out) {
  for (auto& r : rules_) {
    if (r.armed) {
      if (r.monitor.step(t_s, values) == Verdict::kViolated) {
        out.push_back({r.name, t_s});
        r.armed = false;
      } else if (r.monitor.verdict() == Verdict::kSatisfied) {
        r.armed = false;
      }
    } else if (r.rearm && r.monitor.verdict() == Verdict::kViolated) {
      // Start again; while the fresh formula is violated at once it is the same episode.
      r.monitor.reset();
      if (r.monitor.step(t_s, values) != Verdict::kViolated) r.armed = r.monitor.verdict() == Verdict::kPending;
    } else {
      r.monitor.step(t_s, values);
    }
  }
}

}  // namespace kestrel::reasoning
