// Session, part 1 of 3: the W3C SCXML algorithm (spec Appendix D) over state indices in document
// order — the session tree's inbox and timers, construction, start and data initialisation, the
// external/internal queues and the driving loop, event delivery between sessions, the macrostep and
// interpreter exit, and the configuration queries. Transition selection and the microstep (exit and
// entry sets) are in session_microstep.cpp; executable content, <send> and <invoke> in
// session_content.cpp.
#include "session.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <ostream>

#include "kestrel/hcsm/bindings.hpp"
#include "session_internal.hpp"

namespace kestrel::hcsm::detail {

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
  erase_timers_if([&](const Timer& t) { return t.owner == owner; });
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

bool Session::post_external(EventRec&& ev, StepCause cause) {
  if (!running_) return true;
  if (external_.size() >= tree_->max_pending) return false;
  QueuedEvent& slot = external_.push_slot();
  slot.ev = std::move(ev);
  slot.cause = cause;
  return true;
}

void Session::post_internal(EventRec&& ev) { internal_.push(std::move(ev)); }

bool Session::drive() {
  bool did = false;
  if (!tree_->halted.empty()) return false;
  if (running_ && !internal_.empty() && cut_serial_ != tree_->step_serial && tree_->budget > 0) {
    // Left over from a livelock cut (in an earlier step() call) or a delayed #_internal send.
    --tree_->budget;
    begin_record(nullptr, StepCause::Send);
    microsteps_ = 0;
    run_macrostep();
    end_record();
    did = true;
  }
  while (running_ && !external_.empty() && tree_->budget > 0 && tree_->halted.empty()) {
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

bool Session::pending() const {
  if (running_ && (!external_.empty() || !internal_.empty())) return true;
  for (const Child& c : children_)
    if (c.session && c.session->pending()) return true;
  return false;
}

bool Session::queue_to(Session* target, EventRec&& ev, StepCause cause) {
  if (target->post_external(std::move(ev), cause)) return true;
  deliver_error_ = "its event queue is full (" + std::to_string(tree_->max_pending) + " events)";
  return false;
}

bool Session::deliver(TargetKind kind, const std::string& name, EventRec ev, StepCause cause) {
  switch (kind) {
    case TargetKind::Self: return queue_to(this, std::move(ev), cause);
    case TargetKind::Internal:
      ev.type = EventType::Internal;
      post_internal(std::move(ev));
      return true;
    case TargetKind::Parent:
      if (!parent_) return false;
      ev.invokeid = invokeid_;
      return queue_to(parent_, std::move(ev), StepCause::Send);
    case TargetKind::Child: {
      Child* c = find_child(name);
      if (!c || !c->session || !c->session->running()) return false;
      return queue_to(c->session.get(), std::move(ev), StepCause::Send);
    }
    case TargetKind::Http: {
      HttpLink::SendResult r = tree_->http->send(http_reg_, name, ev.data.as_string(), ev.sendid);
      if (!r.ok) {
        deliver_error_ = std::move(r.error);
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
      return queue_to(target, std::move(ev), StepCause::Send);
    }
  }
  return false;
}

// ---------------------------------------------------------------- macrosteps

// The work budget of one virtual instant is spent: the tree stops here, saying where it was.
void Session::halt() {
  std::string states;
  for (const std::string& id : configuration()) states += (states.empty() ? "" : ", ") + id;
  char t[32];
  std::snprintf(t, sizeof t, "%.3f", static_cast<double>(tree_->now.count()) / 1e6);
  tree_->halted = std::to_string(tree_->instant_limit) + " microsteps at t=" + t + " s without virtual time advancing (the chart keeps itself busy: eventless or self-sent "
                  "events in a cycle) in session " + (trace_name_.empty() ? std::string("top") : trace_name_) +
                  ", state(s) [" + states + "], event '" + current_.name + "'";
  if (tracing_) rec_.errors.push_back("halted: " + tree_->halted);
}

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
      if (++tree_->instant_microsteps > tree_->instant_limit) {
        halt();
        return;
      }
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