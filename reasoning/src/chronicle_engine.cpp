// Chronicle recognition engine: partial instances in a pool, indexed by (chronicle, slot, bound
// argument values) so an event only meets the instances it can extend or violate; expiry and delayed
// completion driven by two time-ordered heaps; stale index entries removed by periodic rebuilds.
#include "kestrel/reasoning/chronicle_engine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace kestrel::reasoning {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kEps = 1e-9;
constexpr std::size_t kMaxHits = 32;

std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return x;
}
}  // namespace

// Open addressing (linear probing) from a 64-bit key to the head of a chain in a node pool; cleared
// wholesale by rebuild_index, so nodes are never freed one by one.
struct ChronicleEngine::Index {
  struct Node {
    Ref ref;
    std::uint32_t next;
  };
  static constexpr std::uint32_t kEnd = 0xffffffffu;
  std::vector<std::uint64_t> keys;  // 0 = empty
  std::vector<std::uint32_t> heads;
  std::vector<Node> nodes;
  std::size_t used = 0;

  Index() { reset(1024); }
  void reset(std::size_t cap) {
    keys.assign(cap, 0);
    heads.assign(cap, kEnd);
    nodes.clear();
    used = 0;
  }
  std::size_t slot(std::uint64_t k) const {
    std::size_t mask = keys.size() - 1, i = static_cast<std::size_t>(k) & mask;
    while (keys[i] != 0 && keys[i] != k) i = (i + 1) & mask;
    return i;
  }
  void add(std::uint64_t k, Ref r) {
    k |= 1;
    if (2 * (used + 1) > keys.size()) grow();
    std::size_t i = slot(k);
    if (keys[i] == 0) {
      keys[i] = k;
      ++used;
    }
    nodes.push_back({r, heads[i]});
    heads[i] = static_cast<std::uint32_t>(nodes.size() - 1);
  }
  std::uint32_t find(std::uint64_t k) const {
    std::size_t i = slot(k | 1);
    return keys[i] == 0 ? kEnd : heads[i];
  }
  void grow() {
    std::vector<std::uint64_t> ok = std::move(keys);
    std::vector<std::uint32_t> oh = std::move(heads);
    keys.assign(ok.size() * 2, 0);
    heads.assign(ok.size() * 2, kEnd);
    for (std::size_t j = 0; j < ok.size(); ++j) {
      if (ok[j] == 0) continue;
      std::size_t i = slot(ok[j]);
      keys[i] = ok[j];
      heads[i] = oh[j];
    }
  }
};

struct ChronicleEngine::Match {
  Event e;
  int pattern;
  std::shared_ptr<const Match> prev;
};

struct ChronicleEngine::Instance {
  std::uint32_t gen = 0;
  int chronicle = -1;
  bool alive = false;
  bool complete = false;  // every pattern matched, waiting for a non-occurrence window to close
  std::uint16_t assigned = 0;  // patterns
  std::uint16_t bound = 0;     // variables
  std::uint16_t points = 0;    // time points
  std::array<Symbol, kMaxVars> vars{};
  std::array<double, kMaxPoints> t{};
  std::shared_ptr<const Match> matches;
  std::vector<std::pair<std::uint8_t, double>> hits;  // (window, time) of forbidden events seen early
};

ChronicleEngine::ChronicleEngine(const ChronicleSet& set)
    : set_(set), index_(std::make_unique<Index>()), now_(-kInf) {
  const auto& cs = set_.chronicles;
  masks_.resize(cs.size());
  for (std::size_t c = 0; c < cs.size(); ++c) {
    const auto& ch = cs[c];
    masks_[c].resize(ch.patterns.size() + ch.windows.size());
    auto add = [&](Symbol name, int slot) {
      if (name >= by_name_.size()) by_name_.resize(name + 1);
      by_name_[name].push_back({static_cast<int>(c), slot});
    };
    for (std::size_t k = 0; k < ch.patterns.size(); ++k) add(ch.patterns[k].name, static_cast<int>(k));
    for (std::size_t w = 0; w < ch.windows.size(); ++w)
      add(ch.windows[w].forbidden.name, static_cast<int>(ch.patterns.size() + w));
    Instance blank;
    blank.chronicle = static_cast<int>(c);
    blank.alive = true;
    blanks_.push_back(std::move(blank));
  }
}

ChronicleEngine::~ChronicleEngine() = default;

std::uint64_t ChronicleEngine::key(int chronicle, int slot, std::uint8_t mask,
                                   const std::array<Symbol, kMaxArgs>& vals) const {
  std::uint64_t h = mix((static_cast<std::uint64_t>(chronicle) << 40) ^ (static_cast<std::uint64_t>(slot) << 16) ^ mask);
  for (int i = 0; i < kMaxArgs; ++i)
    if (mask & (1u << i)) h = mix(h ^ (vals[static_cast<std::size_t>(i)] + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(i + 1)));
  return h;
}

std::uint8_t ChronicleEngine::bound_mask(const Instance& inst, const Pattern& p) const {
  std::uint8_t m = 0;
  for (int i = 0; i < p.arity; ++i) {
    const Term& t = p.args[static_cast<std::size_t>(i)];
    if (t.is_var && (inst.bound & (1u << t.var))) m = static_cast<std::uint8_t>(m | (1u << i));
  }
  return m;
}

std::uint32_t ChronicleEngine::allocate() {
  std::uint32_t id;
  if (!free_.empty()) {
    id = free_.back();
    free_.pop_back();
  } else {
    id = static_cast<std::uint32_t>(pool_.size());
    pool_.emplace_back();
  }
  ++stats_.live;
  stats_.peak_live = std::max(stats_.peak_live, stats_.live);
  return id;
}

void ChronicleEngine::release(std::uint32_t id) {
  Instance& inst = pool_[id];
  inst.alive = false;
  inst.complete = false;
  ++inst.gen;
  inst.matches.reset();
  inst.hits.clear();
  free_.push_back(id);
  --stats_.live;
}

double ChronicleEngine::domain_hi(const Instance& inst, int point) const {
  const auto& d = set_.chronicles[static_cast<std::size_t>(inst.chronicle)].dist;
  double hi = kInf;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (inst.points & (1u << i)) hi = std::min(hi, inst.t[i] + d[i][static_cast<std::size_t>(point)]);
  return hi;
}

bool ChronicleEngine::try_assign(const Instance& from, int chronicle, int pattern, const Event& e,
                                 Instance& child) const {
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(chronicle)];
  const Pattern& p = ch.patterns[static_cast<std::size_t>(pattern)];
  if (e.arity != p.arity) return false;
  child.bound = from.bound;
  child.vars = from.vars;
  for (int i = 0; i < p.arity; ++i) {
    const Term& t = p.args[static_cast<std::size_t>(i)];
    Symbol v = e.args[static_cast<std::size_t>(i)];
    if (!t.is_var) {
      if (t.constant != v) return false;
    } else if (child.bound & (1u << t.var)) {
      if (child.vars[t.var] != v) return false;
    } else {
      child.bound = static_cast<std::uint16_t>(child.bound | (1u << t.var));
      child.vars[t.var] = v;
    }
  }
  child.points = from.points;
  child.t = from.t;
  auto place = [&](int point, double value) {
    const auto& d = ch.dist;
    auto pp = static_cast<std::size_t>(point);
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (!(child.points & (1u << i))) continue;
      if (value - child.t[i] > d[i][pp] + kEps || child.t[i] - value > d[pp][i] + kEps) return false;
    }
    child.points = static_cast<std::uint16_t>(child.points | (1u << point));
    child.t[pp] = value;
    return true;
  };
  if (!place(p.end_point, e.t_end)) return false;
  if (p.start_point >= 0 && !place(p.start_point, e.t_start)) return false;
  child.gen = 0;
  child.chronicle = chronicle;
  child.alive = true;
  child.complete = false;
  child.assigned = static_cast<std::uint16_t>(from.assigned | (1u << pattern));
  child.hits = from.hits;
  if (!windows_ok(child)) return false;
  child.matches = std::make_shared<const Match>(Match{e, pattern, from.matches});
  return true;
}

bool ChronicleEngine::windows_ok(const Instance& inst) const {
  if (inst.hits.empty()) return true;
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(inst.chronicle)];
  for (auto [w, t] : inst.hits) {
    const Window& win = ch.windows[w];
    if (!(inst.points & (1u << win.a_point)) || !(inst.points & (1u << win.b_point))) continue;
    double a = inst.t[static_cast<std::size_t>(win.a_point)] + win.a_offset;
    double b = inst.t[static_cast<std::size_t>(win.b_point)] + win.b_offset;
    bool in = (t > a || (!win.a_open && t == a)) && (t < b || (!win.b_open && t == b));
    if (in) return false;
  }
  return true;
}

void ChronicleEngine::forbid(Instance& inst, int window, const Event& e) {
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(inst.chronicle)];
  const Window& w = ch.windows[static_cast<std::size_t>(window)];
  const Pattern& p = w.forbidden;
  if (e.arity != p.arity) return;
  for (int i = 0; i < p.arity; ++i) {
    const Term& t = p.args[static_cast<std::size_t>(i)];
    Symbol v = e.args[static_cast<std::size_t>(i)];
    if (!t.is_var) {
      if (t.constant != v) return;
    } else if ((inst.bound & (1u << t.var)) && inst.vars[t.var] != v) {
      return;
    }
  }
  const double t = e.t_end;
  const bool a_known = inst.points & (1u << w.a_point);
  const bool b_known = inst.points & (1u << w.b_point);
  if (a_known) {
    double a = inst.t[static_cast<std::size_t>(w.a_point)] + w.a_offset;
    if (t < a || (w.a_open && t == a)) return;
    if (b_known) {
      double b = inst.t[static_cast<std::size_t>(w.b_point)] + w.b_offset;
      if (t < b || (!w.b_open && t == b)) kills_.push_back(static_cast<std::uint32_t>(&inst - pool_.data()));
      return;
    }
    // The end is an event still to come (time >= t): the window will contain t.
    if (ch.point_is_arrival[static_cast<std::size_t>(w.b_point)] && w.b_offset >= 0) {
      kills_.push_back(static_cast<std::uint32_t>(&inst - pool_.data()));
      return;
    }
  }
  if (inst.hits.size() >= kMaxHits) inst.hits.erase(inst.hits.begin());
  inst.hits.push_back({static_cast<std::uint8_t>(window), t});
}

void ChronicleEngine::index_instance(std::uint32_t id) {
  const Instance& inst = pool_[id];
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(inst.chronicle)];
  const int np = static_cast<int>(ch.patterns.size());
  auto reg = [&](int slot, const Pattern& p) {
    std::uint8_t m = bound_mask(inst, p);
    auto& ms = masks_[static_cast<std::size_t>(inst.chronicle)][static_cast<std::size_t>(slot)];
    if (std::find(ms.begin(), ms.end(), m) == ms.end()) ms.push_back(m);
    std::array<Symbol, kMaxArgs> vals{};
    for (int i = 0; i < p.arity; ++i) {
      const Term& t = p.args[static_cast<std::size_t>(i)];
      if (t.is_var && (m & (1u << i))) vals[static_cast<std::size_t>(i)] = inst.vars[t.var];
    }
    index_->add(key(inst.chronicle, slot, m, vals), {id, inst.gen});
    ++index_refs_;
  };
  if (!inst.complete)
    for (int k = 0; k < np; ++k)
      if (!(inst.assigned & (1u << k))) reg(k, ch.patterns[static_cast<std::size_t>(k)]);
  for (std::size_t w = 0; w < ch.windows.size(); ++w) {
    const Window& win = ch.windows[w];
    if ((inst.points & (1u << win.b_point)) &&
        inst.t[static_cast<std::size_t>(win.b_point)] + win.b_offset < now_)
      continue;  // closed window: nothing can violate it any more
    reg(np + static_cast<int>(w), win.forbidden);
  }
}

void ChronicleEngine::rebuild_index() {
  std::size_t cap = 1024;
  while (cap < 4 * stats_.live * 2) cap *= 2;
  index_->reset(cap);
  index_refs_ = 0;
  for (auto& ms : masks_)
    for (auto& m : ms) m.clear();
  for (std::uint32_t id = 0; id < pool_.size(); ++id)
    if (pool_[id].alive) index_instance(id);
}

void ChronicleEngine::recognise(const Instance& inst, std::vector<Event>& out, std::vector<Event>& work) {
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(inst.chronicle)];
  Event ev;
  ev.name = ch.name_symbol;
  ev.arity = static_cast<std::uint8_t>(ch.params.size());
  for (std::size_t i = 0; i < ch.params.size(); ++i) ev.args[i] = inst.vars[ch.params[i]];
  ev.t_start = inst.t[static_cast<std::size_t>(ch.start_point)];
  ev.t_end = inst.t[static_cast<std::size_t>(ch.end_point)];
  auto ex = std::make_shared<Explanation>();
  ex->chronicle = inst.chronicle;
  ex->events.resize(ch.patterns.size());
  for (const Match* m = inst.matches.get(); m; m = m->prev.get()) ex->events[static_cast<std::size_t>(m->pattern)] = m->e;
  ex->times.assign(inst.t.begin(), inst.t.begin() + static_cast<long>(ch.point_names.size()));
  ev.because = std::move(ex);
  ++stats_.recognised;
  out.push_back(ev);
  work.push_back(std::move(ev));
}

void ChronicleEngine::settle(Instance&& child, std::vector<Event>& out, std::vector<Event>& work) {
  ++stats_.forks;
  const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(child.chronicle)];
  const auto all = static_cast<std::uint16_t>((1u << ch.patterns.size()) - 1);
  if (child.assigned == all) {
    double wait = -kInf;
    for (const auto& w : ch.windows) wait = std::max(wait, child.t[static_cast<std::size_t>(w.b_point)] + w.b_offset);
    if (wait <= now_) {
      recognise(child, out, work);
      return;
    }
    child.complete = true;
  }
  if (!child.complete) {
    // Events are taken in arrival order: an instance that still needs an event no later than the
    // current time can never be completed.
    for (std::size_t k = 0; k < ch.patterns.size(); ++k)
      if (!(child.assigned & (1u << k)) && domain_hi(child, ch.patterns[k].end_point) <= now_) return;
  }
  std::uint32_t id = allocate();
  child.gen = pool_[id].gen;
  pool_[id] = std::move(child);
  Instance& inst = pool_[id];
  index_instance(id);
  if (inst.complete) {
    double wait = -kInf;
    for (const auto& w : ch.windows) wait = std::max(wait, inst.t[static_cast<std::size_t>(w.b_point)] + w.b_offset);
    pending_.push({wait, id, inst.gen});
  } else {
    double deadline = kInf;
    for (std::size_t k = 0; k < ch.patterns.size(); ++k)
      if (!(inst.assigned & (1u << k))) deadline = std::min(deadline, domain_hi(inst, ch.patterns[k].end_point));
    expiry_.push({deadline, id, inst.gen});
  }
}

void ChronicleEngine::process(const Event& e, std::vector<Event>& out, std::vector<Event>& work) {
  if (e.name >= by_name_.size()) return;
  children_.clear();
  kills_.clear();
  for (auto [c, slot] : by_name_[e.name]) {
    const Chronicle& ch = set_.chronicles[static_cast<std::size_t>(c)];
    const int np = static_cast<int>(ch.patterns.size());
    const Pattern& p = slot < np ? ch.patterns[static_cast<std::size_t>(slot)]
                                 : ch.windows[static_cast<std::size_t>(slot - np)].forbidden;
    if (p.arity != e.arity) continue;
    bool constants_ok = true;
    for (int i = 0; i < p.arity; ++i)
      if (!p.args[static_cast<std::size_t>(i)].is_var && p.args[static_cast<std::size_t>(i)].constant != e.args[static_cast<std::size_t>(i)])
        constants_ok = false;
    if (!constants_ok) continue;
    if (slot < np) {
      Instance child;
      if (try_assign(blanks_[static_cast<std::size_t>(c)], c, slot, e, child)) children_.push_back(std::move(child));
    }
    for (std::uint8_t m : masks_[static_cast<std::size_t>(c)][static_cast<std::size_t>(slot)]) {
      for (std::uint32_t n = index_->find(key(c, slot, m, e.args)); n != Index::kEnd; n = index_->nodes[n].next) {
        const Ref r = index_->nodes[n].ref;
        Instance& inst = pool_[r.id];
        if (inst.gen != r.gen || !inst.alive || inst.chronicle != c) continue;
        if (slot < np) {
          if (inst.complete || (inst.assigned & (1u << slot))) continue;
          Instance child;
          if (try_assign(inst, c, slot, e, child)) children_.push_back(std::move(child));
        } else {
          forbid(inst, slot - np, e);
        }
      }
    }
  }
  for (std::uint32_t id : kills_) {
    if (!pool_[id].alive) continue;
    ++stats_.violated;
    release(id);
  }
  std::vector<Instance> children;
  children.swap(children_);
  for (auto& c : children) settle(std::move(c), out, work);
  children.clear();
  children_.swap(children);
  if (index_refs_ > 6 * stats_.live + 16384) rebuild_index();
}

void ChronicleEngine::advance(double now_s, std::vector<Event>& out) {
  if (!(now_s > now_)) return;
  now_ = now_s;
  std::vector<Event> work;
  while (!expiry_.empty() && expiry_.top().t < now_) {
    Timed x = expiry_.top();
    expiry_.pop();
    Instance& inst = pool_[x.id];
    if (inst.gen != x.gen || !inst.alive || inst.complete) continue;
    ++stats_.expired;
    release(x.id);
  }
  while (!pending_.empty() && pending_.top().t < now_) {
    Timed x = pending_.top();
    pending_.pop();
    Instance& inst = pool_[x.id];
    if (inst.gen != x.gen || !inst.alive || !inst.complete) continue;
    if (windows_ok(inst)) recognise(inst, out, work);
    else ++stats_.violated;
    release(x.id);
  }
  for (std::size_t i = 0; i < work.size(); ++i) {
    Event ev = work[i];
    process(ev, out, work);
  }
}

void ChronicleEngine::push(const Event& e, std::vector<Event>& out) {
  if (e.t_end < now_) {
    ++stats_.late;
    return;
  }
  ++stats_.events;
  advance(e.t_end, out);
  std::vector<Event> work;
  process(e, out, work);
  for (std::size_t i = 0; i < work.size(); ++i) {
    Event ev = work[i];
    process(ev, out, work);
  }
}

void ChronicleEngine::finish(std::vector<Event>& out) {
  if (now_ == -kInf) return;
  advance(std::nextafter(now_, kInf), out);
}

}  // namespace kestrel::reasoning
