// The W3C SCXML algorithm (spec Appendix D) over state indices in document order.
#include "session.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <ostream>

#include "kestrel/hcsm/bindings.hpp"

namespace kestrel::hcsm::detail {
namespace {

constexpr const char* kScxmlType = "http://www.w3.org/TR/scxml/#SCXMLEventProcessor";

bool is_scxml_type(std::string_view t) {
  return t.empty() || t == kScxmlType || t == "scxml" || t == "http://www.w3.org/TR/scxml/" ||
         t == "http://www.w3.org/TR/scxml";
}

/// CSS2 time: "1.5s", "200ms", also "2min", "1h"; a bare number is milliseconds.
std::optional<Time> parse_delay(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  if (s.empty()) return Time{0};
  double v = 0;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || v < 0 || !std::isfinite(v)) return std::nullopt;
  std::string_view unit(r.ptr, static_cast<size_t>(s.data() + s.size() - r.ptr));
  double us;
  if (unit == "ms" || unit.empty()) us = v * 1e3;
  else if (unit == "s") us = v * 1e6;
  else if (unit == "min") us = v * 60e6;
  else if (unit == "h") us = v * 3600e6;
  else return std::nullopt;
  return Time{static_cast<int64_t>(std::llround(us))};
}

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

/// A form value: strings as they are, other scalars as displayed, structures as JSON.
std::string form_value(const Value& v) {
  if (v.is_null()) return {};
  if (const std::string* x = xml_text(v)) return *x;
  if (v.is_string()) return v.as_string();
  if (v.is_list() || v.is_map()) return v.to_json();
  return v.to_display();
}

std::string http_form_body(const std::string& event, const Value& data, bool content) {
  std::string body;
  auto add = [&](std::string_view k, const std::string& v) {
    if (!body.empty()) body += '&';
    body += form_encode(k);
    body += '=';
    body += form_encode(v);
  };
  if (!event.empty()) add("_scxmleventname", event);
  if (content) {
    if (!data.is_null()) add("content", form_value(data));
  } else if (data.is_map()) {
    for (const auto& [k, v] : data.as_map()) add(k, form_value(v));
  }
  return body;
}

}  // namespace

bool Tree::drain_inbox() {
  if (inbox.pending.load(std::memory_order_acquire) == 0) return false;  // no lock when empty
  {
    std::lock_guard lock(inbox.mu);
    batch.swap(inbox.items);
    inbox.pending.store(0, std::memory_order_relaxed);
  }
  for (Inbox::Item& it : batch) {
    Session* s = top;
    if (!it.sessionid.empty()) {
      auto f = sessions.find(it.sessionid);
      s = f == sessions.end() ? nullptr : f->second;
    }
    if (s) s->post_external(std::move(it.ev), it.network ? StepCause::Network : StepCause::External);  // gone: dropped
  }
  batch.clear();
  return true;
}

void Tree::remove_timers(const Session* owner) {
  timers.erase(std::remove_if(timers.begin(), timers.end(), [&](const Timer& t) { return t.owner == owner; }),
               timers.end());
}

Session::Session(std::shared_ptr<const Chart> chart, Tree* tree, Session* parent, std::string sessionid,
                 std::string invokeid, std::string trace_name)
    : chart_(std::move(chart)), m_(chart_->model()), tree_(tree), parent_(parent),
      sessionid_(std::move(sessionid)), invokeid_(std::move(invokeid)), trace_name_(std::move(trace_name)) {
  size_t n = m_.states.size();
  bool any_history = false;
  for (const State& x : m_.states) any_history = any_history || is_history(x);
  // Per-state flags; history bookkeeping only when the chart has history states. Scratch vectors and
  // queues grow on first use and then keep their capacity (no allocation in steady state).
  active_.assign(n, 0);
  if (any_history) {
    history_.resize(n);
    has_history_.assign(n, 0);
  }
  data_initialized_.assign(n, 0);
  default_history_.assign(any_history ? n : 0, -1);
  entry_mark_.assign(n, 0);
  SessionView view;
  view.model = &m_;
  view.active = active_.data();
  view.sessionid = sessionid_;
  view.name = m_.name;
  view.script_budget = tree_->script_budget ? tree_->script_budget : ~uint64_t{0};
  view.script_memory_bytes = tree_->script_memory_bytes;
  if (tree_->http) {
    HttpLink::Registration reg = tree_->http->attach(&tree_->inbox, sessionid_);
    http_reg_ = reg.id;
    view.http_location = std::move(reg.location);
  }
  switch (m_.datamodel) {
    case DatamodelKind::Native: dm_ = make_native_datamodel(view); break;
    case DatamodelKind::Null: dm_ = make_null_datamodel(view); break;
    case DatamodelKind::Ecmascript: dm_ = make_ecma_datamodel(view); break;
  }
  tree_->sessions[sessionid_] = this;
}

Session::~Session() {
  if (http_reg_) tree_->http->detach(http_reg_);
  tree_->remove_timers(this);
  auto it = tree_->sessions.find(sessionid_);
  if (it != tree_->sessions.end() && it->second == this) tree_->sessions.erase(it);
}

// ---------------------------------------------------------------- start, queues, driving

void Session::init_data(int state, const std::vector<std::pair<std::string, Value>>* overrides) {
  if (data_initialized_[static_cast<size_t>(state)]) return;
  data_initialized_[static_cast<size_t>(state)] = 1;
  for (const DataDecl& d : st(state).data) {
    const Value* ov = nullptr;
    if (overrides)
      for (const auto& [k, v] : *overrides)
        if (k == d.id) ov = &v;
    try {
      dm_->initialize(d, ov);
    } catch (const ExecError& e) {
      raise_error("error.execution", std::string("<data id=\"") + d.id + "\">: " + e.what());
    }
  }
}

void Session::start(const std::vector<std::pair<std::string, Value>>* overrides) {
  if (started_) return;
  started_ = true;
  running_ = true;
  begin_record(nullptr, StepCause::Start);
  for (const State& s : m_.states)
    for (const DataDecl& d : s.data) dm_->declare(d);
  if (m_.late_binding) {
    init_data(0, overrides);
  } else {
    for (size_t i = 0; i < m_.states.size(); ++i) init_data(static_cast<int>(i), overrides);
  }
  dm_->set_event(nullptr);
  exec_block(m_.script);
  // enterStates([doc.initial transition])
  enabled_.clear();
  enabled_.push_back(st(0).initial);
  microsteps_ = 0;
  enter_states();
  run_macrostep();
  end_record();
}

void Session::post_external(EventRec&& ev, StepCause cause) {
  if (!running_) return;
  QueuedEvent& slot = external_.push_slot();
  slot.ev = std::move(ev);
  slot.cause = cause;
}

void Session::post_internal(EventRec&& ev) { internal_.push(std::move(ev)); }

bool Session::drive() {
  bool did = false;
  if (running_ && !internal_.empty() && cut_serial_ != tree_->step_serial && tree_->budget > 0) {
    // Left over from a livelock cut (in an earlier step() call) or a delayed #_internal send.
    --tree_->budget;
    begin_record(nullptr, StepCause::Send);
    microsteps_ = 0;
    run_macrostep();
    end_record();
    did = true;
  }
  while (running_ && !external_.empty() && tree_->budget > 0) {
    --tree_->budget;
    QueuedEvent& q = external_.front();
    StepCause cause = q.cause;
    current_ = std::move(q.ev);
    external_.drop_front();
    process_external(cause);
    did = true;
  }
  for (size_t i = 0; i < children_.size(); ++i)
    if (children_[i].session) did = children_[i].session->drive() || did;
  // Drop cancelled children; finished ones stay until their state exits (finalize still applies).
  children_.erase(std::remove_if(children_.begin(), children_.end(), [](const Child& c) { return !c.session; }),
                  children_.end());
  return did;
}

bool Session::deliver(TargetKind kind, const std::string& name, EventRec ev, StepCause cause) {
  switch (kind) {
    case TargetKind::Self: post_external(std::move(ev), cause); return true;
    case TargetKind::Internal:
      ev.type = EventType::Internal;
      post_internal(std::move(ev));
      return true;
    case TargetKind::Parent:
      if (!parent_) return false;
      ev.invokeid = invokeid_;
      parent_->post_external(std::move(ev), StepCause::Send);
      return true;
    case TargetKind::Child: {
      Child* c = find_child(name);
      if (!c || !c->session || !c->session->running()) return false;
      c->session->post_external(std::move(ev), StepCause::Send);
      return true;
    }
    case TargetKind::Http: {
      HttpLink::SendResult r = tree_->http->send(http_reg_, name, ev.data.as_string(), ev.sendid);
      if (!r.ok) {
        http_error_ = std::move(r.error);
        return false;
      }
      // A local receiver has queued the event already: take it in now, ahead of later sends.
      if (r.local) tree_->drain_inbox();
      return true;
    }
    case TargetKind::SessionId: {
      auto it = tree_->sessions.find(name);
      if (it == tree_->sessions.end() || !it->second->running()) return false;
      Session* target = it->second;
      if (target == parent_) ev.invokeid = invokeid_;
      target->post_external(std::move(ev), StepCause::Send);
      return true;
    }
  }
  return false;
}

// ---------------------------------------------------------------- macrosteps

void Session::begin_record(const EventRec* ev, StepCause cause) {
  tracing_ = tree_->trace != nullptr;
  if (!tracing_) return;
  rec_ = MacrostepRecord{};
  rec_.t = tree_->now;
  rec_.cause = cause;
  rec_.session = trace_name_;
  if (ev) rec_.event = ev->name;
}

void Session::end_record() {
  if (!tracing_) return;
  rec_.configuration = configuration();
  rec_.finished = finished_;
  tree_->trace->macrostep(rec_);
  tracing_ = false;
}

void Session::run_macrostep() {
  while (running_) {
    bool done = false;
    while (running_ && !done) {
      if (++microsteps_ > tree_->microstep_limit) {
        internal_.clear();
        std::string msg = "microstep limit (" + std::to_string(tree_->microstep_limit) +
                          ") reached: livelock cut short";
        if (tracing_) rec_.errors.push_back(msg);
        EventRec e;
        e.name = "error.execution";
        e.type = EventType::Platform;
        e.data = Value(msg);
        microsteps_ = 0;
        internal_.push(std::move(e));
        cut_serial_ = tree_->step_serial;
        return;  // the error is processed in the next step() call
      }
      select_transitions(nullptr);
      if (enabled_.empty()) {
        if (internal_.empty()) {
          done = true;
        } else {
          internal_.pop_into(current_);
          if (tracing_) rec_.internal_events.push_back(current_.name);
          dm_->set_event(&current_);
          select_transitions(&current_);
        }
      }
      if (!enabled_.empty()) microstep();
    }
    if (!running_) break;
    start_invokes();
    if (!internal_.empty()) continue;
    break;
  }
  if (!running_) exit_interpreter();
}

void Session::process_external(StepCause cause) {
  begin_record(&current_, cause);
  microsteps_ = 0;
  if (!current_.invokeid.empty() &&
      std::find(cancelled_invokes_.begin(), cancelled_invokes_.end(), current_.invokeid) != cancelled_invokes_.end()) {
    end_record();
    return;  // events from a cancelled invocation are ignored
  }
  dm_->set_event(&current_);
  for (Child& c : children_) {
    if (!c.session || !active_[static_cast<size_t>(c.state)]) continue;
    if (!current_.invokeid.empty() && c.invokeid == current_.invokeid) exec_block(c.inv->finalize);
    if (c.autoforward && c.session->running()) c.session->post_external(EventRec(current_), StepCause::Send);
  }
  select_transitions(&current_);
  if (!enabled_.empty()) microstep();
  run_macrostep();
  end_record();
}

void Session::exit_interpreter() {
  // Run the remaining configuration's onexit handlers in exit order (reverse document order) and
  // cancel its invocations. The configuration itself is kept, so that finished() sessions still
  // report the final state they stopped in (as SCION and Qt SCXML do).
  for (int s = static_cast<int>(m_.states.size()) - 1; s > 0; --s) {
    if (!active_[static_cast<size_t>(s)]) continue;
    for (const Block& b : st(s).onexit) exec_block(b);
    cancel_invokes(s);
  }
  tree_->remove_timers(this);
  if (finished_ && parent_ && !invokeid_.empty()) {
    EventRec e;
    e.name = "done.invoke." + invokeid_;
    e.type = EventType::External;
    e.invokeid = invokeid_;
    e.origin = "#_scxml_" + sessionid_;
    e.origintype = kScxmlType;
    if (done_state_) {
      for (size_t i = 1; i < m_.states.size(); ++i)
        if (st(static_cast<int>(i)).id == *done_state_) e.data = done_data(static_cast<int>(i));
    }
    parent_->post_external(std::move(e), StepCause::Send);
  }
}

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

// ---------------------------------------------------------------- executable content

void Session::raise_error(const char* name, const std::string& msg, const std::string& sendid, const char* tag,
                          int line, int col) {
  EventRec e;
  e.name = name;
  e.type = EventType::Platform;
  e.sendid = sendid;
  // Error data names the element and where it is, as SCION does: {tagname, line, column, reason}.
  ValueMap data;
  if (tag) data.emplace_back("tagname", Value(tag));
  if (line > 0) {
    data.emplace_back("line", Value(line));
    data.emplace_back("column", Value(col));
  }
  data.emplace_back("reason", Value(msg));
  e.data = Value(std::move(data));
  internal_.push(std::move(e));
  if (tracing_) rec_.errors.push_back(std::string(name) + ": " + msg);
}

bool Session::exec_block(const Block& b) {
  for (const Action& a : b) {
    try {
      exec_action(a);
    } catch (const ExecError& e) {
      int line = e.tag ? e.line : a.line, col = e.tag ? e.col : a.col;
      raise_error(e.event, std::string(e.what()) + " (" + m_.source_name + ":" + std::to_string(line) + ")",
                  e.sendid, e.tag, line, col);
      return false;
    }
  }
  return true;
}

Value Session::content_value(const Content& c) {
  if (c.expr) return dm_->evaluate(c.expr);
  return dm_->content_value(c.text);
}

Value Session::eval_params(const std::vector<Expr>& namelist, const std::vector<Param>& params, bool* any) {
  ValueMap out;
  for (const Expr& n : namelist) {
    if (!dm_->is_location(n)) throw ExecError("namelist: '" + n.text + "' is not a location");
    out.emplace_back(n.text, dm_->evaluate(n));
  }
  for (const Param& p : params) {
    if (p.location && !dm_->is_location(p.location))
      throw ExecError("<param name=\"" + p.name + "\">: '" + p.location.text + "' is not a location");
    out.emplace_back(p.name, dm_->evaluate(p.expr ? p.expr : p.location));
  }
  *any = !out.empty();
  return out.empty() ? Value() : Value(std::move(out));
}

Value Session::done_data(int s) {
  const DoneData& dd = st(s).donedata;
  if (!dd.present) return Value();
  try {
    if (dd.content.present) return content_value(dd.content);
    bool any = false;
    return eval_params({}, dd.params, &any);
  } catch (const ExecError& e) {
    raise_error("error.execution", std::string("<donedata>: ") + e.what());
    return Value();
  }
}

namespace {
const char* tag_of(ActionKind k) {
  switch (k) {
    case ActionKind::Raise: return "raise";
    case ActionKind::Send: return "send";
    case ActionKind::Cancel: return "cancel";
    case ActionKind::Log: return "log";
    case ActionKind::Assign: return "assign";
    case ActionKind::If: return "if";
    case ActionKind::Foreach: return "foreach";
    case ActionKind::Script: return "script";
  }
  return "?";
}
}  // namespace

void Session::exec_action(const Action& a) {
  try {
    exec_action_inner(a);
  } catch (ExecError& e) {
    if (!e.tag) {
      e.tag = tag_of(a.kind);
      e.line = a.line;
      e.col = a.col;
    }
    throw;
  }
}

void Session::exec_action_inner(const Action& a) {
  switch (a.kind) {
    case ActionKind::Raise: {
      EventRec e;
      e.name = a.name;
      e.type = EventType::Internal;
      internal_.push(std::move(e));
      return;
    }
    case ActionKind::Log: {
      Value v = a.expr ? dm_->evaluate(a.expr) : Value();
      std::string line = a.name.empty() ? v.to_display() : a.name + (a.expr ? ": " + v.to_display() : "");
      if (tracing_) rec_.logs.push_back(line);
      if (tree_->log) *tree_->log << line << '\n';
      return;
    }
    case ActionKind::Assign:
      if (a.expr) dm_->assign(a.location, a.expr);
      else dm_->assign_value(a.location, dm_->content_value(a.content.text));
      return;
    case ActionKind::Script: dm_->script(a.expr); return;
    case ActionKind::If:
      for (size_t i = 0; i < a.conds.size(); ++i) {
        if (!a.conds[i] || dm_->condition(a.conds[i])) {
          for (const Action& x : a.branches[i]) exec_action(x);
          return;
        }
      }
      return;
    case ActionKind::Foreach: exec_foreach(a); return;
    case ActionKind::Cancel: {
      std::string id = a.expr ? dm_->evaluate(a.expr).to_display() : a.name;
      auto& ts = tree_->timers;
      ts.erase(std::remove_if(ts.begin(), ts.end(), [&](const Timer& t) { return t.owner == this && t.sendid == id; }),
               ts.end());
      return;
    }
    case ActionKind::Send: exec_send(a); return;
  }
}

void Session::exec_foreach(const Action& a) {
  std::vector<Value> items = dm_->iterate(a.expr);
  dm_->ensure_variable(a.location);
  if (a.index) dm_->ensure_variable(a.index);
  if (!dm_->is_location(a.location)) throw ExecError("<foreach> item '" + a.location.text + "' is not a variable");
  if (a.index && !dm_->is_location(a.index)) throw ExecError("<foreach> index '" + a.index.text + "' is not a variable");
  for (size_t i = 0; i < items.size(); ++i) {
    dm_->assign_value(a.location, items[i]);
    if (a.index) dm_->assign_value(a.index, Value(static_cast<int64_t>(i)));
    for (const Action& x : a.branches[0]) exec_action(x);
  }
}

void Session::exec_send(const Action& a) {
  const SendSpec& s = *a.send;
  std::string sendid = s.id;
  if (s.idlocation) {
    sendid = sessionid_ + ".send." + std::to_string(++send_counter_);
    dm_->assign_value(s.idlocation, Value(sendid));
  }
  EventRec e;
  e.name = s.eventexpr ? dm_->evaluate(s.eventexpr).to_display() : s.event;
  std::string target = s.targetexpr ? dm_->evaluate(s.targetexpr).to_display() : s.target;
  std::string type = s.typeexpr ? dm_->evaluate(s.typeexpr).to_display() : s.type;
  Time delay{0};
  if (s.delayexpr || !s.delay.empty()) {
    std::string d;
    if (s.delayexpr) {
      Value dv = dm_->evaluate(s.delayexpr);
      d = dv.is_number() ? std::to_string(dv.as_double()) + "ms" : dv.to_display();
    } else {
      d = s.delay;
    }
    auto pd = parse_delay(d);
    if (!pd) throw ExecError("bad delay '" + d + "' (expected e.g. 500ms, 1.5s)");
    delay = *pd;
  }
  if (s.content.present) {
    e.data = content_value(s.content);
  } else {
    bool any = false;
    e.data = eval_params(s.namelist, s.params, &any);
  }
  TargetKind kind = TargetKind::Self;
  std::string name;
  if (is_basic_http_type(type) && tree_->http) {
    // C.2.2: POST parameters _scxmleventname, the namelist and <param>s, or "content" for <content>.
    if (target.empty()) {
      raise_error("error.communication", "BasicHTTP <send> without a target", sendid, "send", a.line, a.col);
      return;
    }
    kind = TargetKind::Http;
    name = target;
    e.data = Value(http_form_body(e.name, e.data, s.content.present));
  } else if (!is_scxml_type(type)) {
    throw ExecError("unsupported send type '" + type + "'" +
                        (is_basic_http_type(type) ? " (no BasicHTTP processor configured)" : ""),
                    "error.execution", sendid);
  } else if (target.empty()) kind = TargetKind::Self;
  else if (target == "#_internal") kind = TargetKind::Internal;
  else if (target == "#_parent") kind = TargetKind::Parent;
  else if (target.rfind("#_scxml_", 0) == 0) {
    kind = TargetKind::SessionId;
    name = target.substr(8);
  } else if (target.rfind("#_", 0) == 0) {
    kind = TargetKind::Child;
    name = target.substr(2);
  } else {
    throw ExecError("unsupported send target '" + target + "'", "error.execution", sendid);
  }
  e.type = EventType::External;
  e.sendid = sendid;
  e.origin = "#_scxml_";
  e.origin += sessionid_;
  e.origintype = kScxmlType;
  if (tracing_) rec_.sends.push_back(e.name + (target.empty() ? "" : "->" + target));
  if (delay.count() > 0) {
    Timer t;
    t.due = tree_->now + delay;
    t.seq = ++tree_->seq;
    t.owner = this;
    t.sendid = sendid;
    t.target = kind;
    t.target_name = std::move(name);
    t.event = std::move(e);
    auto& ts = tree_->timers;
    auto pos = std::upper_bound(ts.begin(), ts.end(), t, [](const Timer& x, const Timer& y) {
      return x.due < y.due || (x.due == y.due && x.seq < y.seq);
    });
    ts.insert(pos, std::move(t));
    return;
  }
  if (!deliver(kind, name, std::move(e), StepCause::Send)) {
    std::string why = "cannot reach send target '" + target + "'";
    if (kind == TargetKind::Http) why += ": " + http_error_;
    raise_error("error.communication", why, sendid);
  }
}

// ---------------------------------------------------------------- invoke

Session::Child* Session::find_child(std::string_view invokeid) {
  for (Child& c : children_)
    if (c.invokeid == invokeid) return &c;
  return nullptr;
}

void Session::start_invokes() {
  if (states_to_invoke_.empty()) return;
  std::vector<int> todo;
  todo.swap(states_to_invoke_);
  std::sort(todo.begin(), todo.end());
  for (int s : todo)
    for (const Invoke& inv : st(s).invokes) {
      if (!active_[static_cast<size_t>(s)]) break;
      start_invoke(inv);
    }
}

void Session::start_invoke(const Invoke& inv) {
  std::string id = inv.id;
  try {
    if (id.empty()) {
      id = st(inv.state).id + "." + sessionid_ + "." + std::to_string(++invoke_counter_);
      if (inv.idlocation) dm_->assign_value(inv.idlocation, Value(id));
    }
    std::string type = inv.typeexpr ? dm_->evaluate(inv.typeexpr).to_display() : inv.type;
    if (!type.empty() && !is_scxml_type(type)) throw ExecError("unsupported invoke type '" + type + "'");
    int depth = 1;
    for (const Session* p = parent_; p; p = p->parent_) ++depth;
    if (depth > tree_->max_invoke_depth)
      throw ExecError("<invoke> nested " + std::to_string(depth) + " deep, over the limit of " +
                      std::to_string(tree_->max_invoke_depth) + " (does a chart invoke itself?)");
    std::shared_ptr<const Chart> chart = inv.inline_chart;
    LoadOptions lo;
    lo.bindings = m_.bindings;
    lo.allowed_roots = m_.access.roots;
    lo.max_file_bytes = m_.access.max_bytes;
    if (!chart) {
      if (inv.content.present) {
        Value v = content_value(inv.content);
        std::string text = xml_text(v) ? *xml_text(v) : v.to_display();
        chart = load_chart_text(text, m_.source_name + "#" + id, lo);
      } else {
        std::string src = inv.srcexpr ? dm_->evaluate(inv.srcexpr).to_display() : inv.src;
        if (src.empty()) throw ExecError("<invoke> needs src, srcexpr or <content>");
        if (inv.srcexpr) src = resolve_ref(src, m_.base_dir).string();
        try {
          check_inside(m_.access, src);
        } catch (const std::runtime_error& e) {
          throw ExecError(e.what());
        }
        chart = load_chart(src, lo);
      }
    }
    bool any = false;
    Value params = eval_params(inv.namelist, inv.params, &any);
    std::vector<std::pair<std::string, Value>> overrides;
    if (any)
      for (const auto& [k, v] : params.as_map()) overrides.emplace_back(k, v);
    Child c;
    c.invokeid = id;
    c.state = inv.state;
    c.invoke_index = inv.index_in_state;
    c.autoforward = inv.autoforward;
    c.inv = &inv;
    std::string child_sid = sessionid_ + "." + std::to_string(++invoke_counter_);
    std::string tname = trace_name_.empty() ? id : trace_name_ + "/" + id;
    c.session = std::make_unique<Session>(chart, tree_, this, child_sid, id, tname);
    Session* child = c.session.get();
    children_.push_back(std::move(c));
    child->start(&overrides);
  } catch (const LoadError& e) {
    raise_error("error.execution", std::string("<invoke>: ") + e.what());
  } catch (const ExecError& e) {
    raise_error("error.execution", std::string("<invoke>: ") + e.what());
  }
}

void Session::cancel_invokes(int state) {
  for (Child& c : children_) {
    if (c.state != state || !c.session) continue;
    if (c.session->running()) cancelled_invokes_.push_back(c.invokeid);  // finished: its done.invoke stands
    c.session.reset();
  }
}

// ---------------------------------------------------------------- queries

std::vector<std::string> Session::configuration() const {
  std::vector<std::string> out;
  for (size_t i = 1; i < m_.states.size(); ++i)
    if (active_[i] && is_atomic(m_.states[i])) out.push_back(m_.states[i].id);
  std::sort(out.begin(), out.end());
  return out;
}

bool Session::is_active(std::string_view id) const {
  for (size_t i = 1; i < m_.states.size(); ++i)
    if (m_.states[i].id == id) return active_[i] != 0;
  return false;
}

std::optional<Value> Session::variable(std::string_view name) const { return dm_->variable(name); }

}  // namespace kestrel::hcsm::detail
