// Session, part 2 of 3: transition selection and the microstep of the W3C SCXML algorithm (spec
// Appendix D) — which enabled transitions are selected for an event (document order, conflicts
// resolved by the source state's depth), their effective targets and transition domains (LCCA), the
// exit set, and the entry set with default initial states, history and final-state detection
// (done.state events). The configuration is a byte per state; for_each_set scans it eight states per
// 64-bit load. See session.cpp for the macrostep that drives it.
#include "session.hpp"

#include <algorithm>
#include <cstring>

namespace kestrel::hcsm::detail {
namespace {

/// Calls f(s) for every s in [lo, hi] with a[s] != 0, ascending. The configuration is a byte per
/// state and mostly zeros: eight states are skipped per 64-bit load.
template <class F>
inline void for_each_set(const uint8_t* a, int lo, int hi, F&& f) {
  int s = lo;
  for (; s + 7 <= hi; s += 8) {
    uint64_t w;
    std::memcpy(&w, a + s, 8);
    if (w == 0) continue;
    for (int k = 0; k < 8; ++k)
      if (a[s + k]) f(s + k);
  }
  for (; s <= hi; ++s)
    if (a[s]) f(s);
}

/// The same, descending.
template <class F>
inline void for_each_set_desc(const uint8_t* a, int lo, int hi, F&& f) {
  int s = hi;
  for (; s - 7 >= lo; s -= 8) {
    uint64_t w;
    std::memcpy(&w, a + s - 7, 8);
    if (w == 0) continue;
    for (int k = 0; k < 8; ++k)
      if (a[s - k]) f(s - k);
  }
  for (; s >= lo; --s)
    if (a[s]) f(s);
}

}  // namespace

// ---------------------------------------------------------------- transition selection

bool Session::matches(const Transition& t, const std::string& name) const {
  for (const std::string& d : t.events) {
    if (d == "*") return true;
    if (name.size() >= d.size() && name.compare(0, d.size(), d) == 0 &&
        (name.size() == d.size() || name[d.size()] == '.'))
      return true;
  }
  return false;
}

bool Session::cond_ok(const Transition& t) {
  if (!t.cond) return true;
  try {
    return dm_->condition(t.cond);
  } catch (const ExecError& e) {
    raise_error("error.execution", "cond '" + t.cond.text + "': " + e.what(), {}, "transition", t.line, t.col);
    return false;
  }
}

void Session::select_transitions(const EventRec* ev) {
  enabled_.clear();
  if (!ev && !m_.any_eventless) return;
  int n = static_cast<int>(m_.states.size());
  for_each_set(active_.data(), 1, n - 1, [&](int s) {
    if (!is_atomic(st(s))) return;
    for (int a = s; a >= 0; a = st(a).parent) {
      bool found = false;
      for (int ti : st(a).transitions) {
        const Transition& t = tr(ti);
        if (ev ? (t.events.empty() || !matches(t, ev->name)) : !t.events.empty()) continue;
        if (!cond_ok(t)) continue;
        if (std::find(enabled_.begin(), enabled_.end(), ti) == enabled_.end()) enabled_.push_back(ti);
        found = true;
        break;
      }
      if (found) break;
    }
  });
  if (enabled_.size() > 1) remove_conflicting();
}

void Session::effective_targets(int ti, std::vector<int>& out) {
  for (int s : tr(ti).targets) {
    if (is_history(st(s))) {
      if (has_history_[static_cast<size_t>(s)]) {
        for (int h : history_[static_cast<size_t>(s)])
          if (std::find(out.begin(), out.end(), h) == out.end()) out.push_back(h);
      } else {
        effective_targets(st(s).initial, out);
      }
    } else if (std::find(out.begin(), out.end(), s) == out.end()) {
      out.push_back(s);
    }
  }
}

int Session::lcca(int head, const std::vector<int>& rest) {
  for (int anc = st(head).parent; anc >= 0; anc = st(anc).parent) {
    if (!is_compound_or_root(st(anc))) continue;
    bool all = true;
    for (int s : rest)
      if (!is_desc(anc, s)) {
        all = false;
        break;
      }
    if (all) return anc;
  }
  return 0;
}

int Session::domain_of(int ti) {
  const Transition& t = tr(ti);
  if (t.domain != -2) return t.domain;
  tmp_targets_.clear();
  effective_targets(ti, tmp_targets_);
  if (tmp_targets_.empty()) return -1;
  if (t.source == 0) return 0;
  if (t.internal && st(t.source).kind == StateKind::Compound) {
    bool all = true;
    for (int s : tmp_targets_) all = all && is_desc(t.source, s);
    if (all) return t.source;
  }
  return lcca(t.source, tmp_targets_);
}

void Session::remove_conflicting() {
  // Two exit sets intersect iff one domain is the other or its ancestor: the exit set of a
  // transition is the active part of its domain's subtree, never empty (the source is an active
  // proper descendant, or the active compound domain itself for an internal transition), and
  // subtrees are nested or disjoint. So no set is ever materialised here.
  filtered_.clear();
  for (int t1 : enabled_) {
    int d1 = domain_of(t1);
    bool preempted = false;
    for (size_t k = 0; k < filtered_.size();) {
      int t2 = filtered_[k];
      int d2 = domain_of(t2);
      bool intersect = d1 >= 0 && d2 >= 0 && (d1 == d2 || is_desc(d1, d2) || is_desc(d2, d1));
      if (intersect) {
        if (is_desc(tr(t2).source, tr(t1).source)) {
          filtered_.erase(filtered_.begin() + static_cast<ptrdiff_t>(k));
          continue;
        }
        preempted = true;
        break;
      }
      ++k;
    }
    if (!preempted) filtered_.push_back(t1);
  }
  enabled_.swap(filtered_);
}

// ---------------------------------------------------------------- microstep

void Session::microstep() {
  exit_states();
  for (int ti : enabled_) {
    if (tracing_) {
      TransitionRecord r;
      r.source = st(tr(ti).source).id;
      for (int t : tr(ti).targets) r.targets.push_back(st(t).id);
      r.event = tr(ti).event_text;
      rec_.transitions.push_back(std::move(r));
    }
    exec_block(tr(ti).actions);
  }
  enter_states();
}

void Session::exit_states() {
  // Exit sets of the (conflict-free) enabled transitions are disjoint subtrees: collect each in
  // reverse document order, then merge.
  exit_list_.clear();
  for (int ti : enabled_) {
    int d = domain_of(ti);
    if (d < 0) continue;
    for_each_set_desc(active_.data(), d + 1, st(d).last_descendant, [&](int s) { exit_list_.push_back(s); });
  }
  if (exit_list_.empty()) return;
  if (enabled_.size() > 1) {
    std::sort(exit_list_.begin(), exit_list_.end(), std::greater<int>());
    exit_list_.erase(std::unique(exit_list_.begin(), exit_list_.end()), exit_list_.end());
  }
  if (!states_to_invoke_.empty())
    states_to_invoke_.erase(std::remove_if(states_to_invoke_.begin(), states_to_invoke_.end(),
                                           [&](int s) {
                                             return std::find(exit_list_.begin(), exit_list_.end(), s) !=
                                                    exit_list_.end();
                                           }),
                            states_to_invoke_.end());
  for (int s : exit_list_) {
    for (int h : st(s).history) {
      std::vector<int>& hv = history_[static_cast<size_t>(h)];
      hv.clear();
      bool deep = st(h).kind == StateKind::HistoryDeep;
      for (int x = s + 1; x <= st(s).last_descendant; ++x) {
        if (!active_[static_cast<size_t>(x)]) continue;
        if (deep ? is_atomic(st(x)) : st(x).parent == s) hv.push_back(x);
      }
      has_history_[static_cast<size_t>(h)] = 1;
    }
  }
  for (int s : exit_list_) {
    for (const Block& b : st(s).onexit) exec_block(b);
    cancel_invokes(s);
    active_[static_cast<size_t>(s)] = 0;
    if (tracing_) rec_.exited.push_back(st(s).id);
  }
}

void Session::add_entry(int s) {
  if (!entry_mark_[static_cast<size_t>(s)]) {
    entry_mark_[static_cast<size_t>(s)] = 1;
    entry_.push_back(s);
  }
}

bool Session::entry_contains_desc_of(int s) const {
  for (int x = s + 1; x <= st(s).last_descendant; ++x)
    if (entry_mark_[static_cast<size_t>(x)]) return true;
  return false;
}

void Session::add_descendants(int s) {
  const State& S = st(s);
  if (is_history(S)) {
    if (has_history_[static_cast<size_t>(s)]) {
      for (int x : history_[static_cast<size_t>(s)]) add_descendants(x);
      for (int x : history_[static_cast<size_t>(s)]) add_ancestors(x, S.parent);
    } else {
      default_history_[static_cast<size_t>(S.parent)] = S.initial;
      for (int x : tr(S.initial).targets) add_descendants(x);
      for (int x : tr(S.initial).targets) add_ancestors(x, S.parent);
    }
    return;
  }
  add_entry(s);
  if (S.kind == StateKind::Compound) {
    if (std::find(default_entry_.begin(), default_entry_.end(), s) == default_entry_.end())
      default_entry_.push_back(s);
    for (int x : tr(S.initial).targets) add_descendants(x);
    for (int x : tr(S.initial).targets) add_ancestors(x, s);
  } else if (S.kind == StateKind::Parallel) {
    for (int c : S.children) {
      if (is_history(st(c))) continue;
      if (!entry_contains_desc_of(c) && !entry_mark_[static_cast<size_t>(c)]) add_descendants(c);
    }
  }
}

void Session::add_ancestors(int s, int ancestor) {
  for (int a = st(s).parent; a > 0 && a != ancestor; a = st(a).parent) {
    add_entry(a);
    if (st(a).kind == StateKind::Parallel) {
      for (int c : st(a).children) {
        if (is_history(st(c))) continue;
        if (!entry_contains_desc_of(c) && !entry_mark_[static_cast<size_t>(c)]) add_descendants(c);
      }
    }
  }
}

bool Session::in_final(int s) const {
  const State& S = st(s);
  if (S.kind == StateKind::Compound) {
    for (int c : S.children)
      if (st(c).kind == StateKind::Final && active_[static_cast<size_t>(c)]) return true;
    return false;
  }
  if (S.kind == StateKind::Parallel) {
    for (int c : S.children)
      if (!is_history(st(c)) && !in_final(c)) return false;
    return true;
  }
  return false;
}

void Session::enter_states() {
  entry_.clear();
  default_entry_.clear();
  for (int ti : enabled_) {
    for (int s : tr(ti).targets) add_descendants(s);
    int anc = domain_of(ti);
    targets_.clear();
    effective_targets(ti, targets_);
    for (int s : targets_) add_ancestors(s, anc);
  }
  std::sort(entry_.begin(), entry_.end());
  for (int s : entry_) entry_mark_[static_cast<size_t>(s)] = 0;
  for (int s : entry_) {
    const State& S = st(s);
    active_[static_cast<size_t>(s)] = 1;
    if (tracing_) rec_.entered.push_back(S.id);
    if (!S.invokes.empty()) states_to_invoke_.push_back(s);
    if (m_.late_binding) init_data(s, nullptr);
    for (const Block& b : S.onentry) exec_block(b);
    if (std::find(default_entry_.begin(), default_entry_.end(), s) != default_entry_.end())
      exec_block(tr(S.initial).actions);
    if (int h = default_history_.empty() ? -1 : default_history_[static_cast<size_t>(s)]; h >= 0) {
      default_history_[static_cast<size_t>(s)] = -1;
      exec_block(tr(h).actions);
    }
    if (S.kind == StateKind::Final) {
      if (S.parent == 0) {
        running_ = false;
        finished_ = true;
        done_state_ = S.id;
      } else {
        int parent = S.parent, grand = st(parent).parent;
        EventRec e;
        e.name = S.done_event;
        e.type = EventType::Internal;
        e.data = done_data(s);
        internal_.push(std::move(e));
        if (grand > 0 && st(grand).kind == StateKind::Parallel) {
          bool all = true;
          for (int c : st(grand).children)
            if (!is_history(st(c)) && !in_final(c)) all = false;
          if (all) {
            EventRec g;
            g.name = "done.state." + st(grand).id;
            g.type = EventType::Internal;
            internal_.push(std::move(g));
          }
        }
      }
    }
  }
  for (int& h : default_history_) h = -1;
}

}  // namespace kestrel::hcsm::detail
