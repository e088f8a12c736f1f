// Session: one running SCXML session (the top-level interpreter or an <invoke>d child), implementing
// the W3C algorithm of spec Appendix D over state indices. Sessions of one tree share a Tree: the
// clock, the timer list (so delayed sends of all sessions fire in time order), and the session table.
#pragma once

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "datamodel.hpp"
#include "event_rec.hpp"
#include "http_link.hpp"
#include "kestrel/hcsm/interpreter.hpp"
#include "model.hpp"
#include "ring.hpp"

namespace kestrel::hcsm::detail {

class Session;

enum class TargetKind : uint8_t { Self, Internal, Parent, Child, SessionId, Http };

struct Timer {
  Time due{0};
  uint64_t seq = 0;
  Session* owner = nullptr;
  std::string sendid;
  TargetKind target = TargetKind::Self;
  std::string target_name;  // child invoke id or session id; Http: the target URL
  EventRec event;           // Http: event.data is the encoded form body
};

struct Tree {
  Time now{0};
  // Delayed sends, a binary min-heap on (due, seq) in a vector: O(log n) to add or fire, and no
  // allocation per send once the vector has grown (a sorted vector made every insertion linear).
  std::vector<Timer> timers;
  static bool later(const Timer& a, const Timer& b) { return a.due > b.due || (a.due == b.due && a.seq > b.seq); }
  void push_timer(Timer&& t) {
    timers.push_back(std::move(t));
    std::push_heap(timers.begin(), timers.end(), later);
  }
  const Timer& first_timer() const { return timers.front(); }
  Timer pop_timer() {
    std::pop_heap(timers.begin(), timers.end(), later);
    Timer t = std::move(timers.back());
    timers.pop_back();
    return t;
  }
  template <class Pred>
  void erase_timers_if(Pred pred) {
    if (std::erase_if(timers, pred) > 0) std::make_heap(timers.begin(), timers.end(), later);
  }
  uint64_t seq = 0;
  std::map<std::string, Session*, std::less<>> sessions;
  TraceSink* trace = nullptr;
  std::ostream* log = nullptr;
  int microstep_limit = 10000;
  long budget = 0;  // macrosteps left in the current step() call
  // Work at one virtual instant, across step() calls: microsteps of every session since `now` last
  // advanced. Beyond instant_limit the tree halts (`halted` says why): a chart that keeps itself
  // busy without letting time advance cannot hold its host for ever.
  uint64_t instant_microsteps = 0;
  uint64_t instant_limit = 1'000'000;
  size_t max_pending = 100'000;  // delayed sends pending in the tree; events queued per session
  std::string halted;
  void advance(Time to) {
    if (to > now) {
      now = to;
      instant_microsteps = 0;
    }
  }
  uint64_t step_serial = 0;  // counts step() calls: a livelock cut resumes in the next one
  Inbox inbox;               // events from other threads (enqueue, the HTTP server)
  std::vector<Inbox::Item> batch;
  HttpLink* http = nullptr;  // BasicHTTP processor, when the host gave one
  uint64_t script_budget = 1'000'000;
  uint64_t script_memory_bytes = 64u << 20;
  int max_invoke_depth = 16;
  Session* top = nullptr;
  void remove_timers(const Session* owner);
  /// Moves the inbox into the sessions' external queues (in arrival order); true if it held anything.
  bool drain_inbox();
};

struct QueuedEvent {
  EventRec ev;
  StepCause cause = StepCause::External;
};

class Session {
 public:
  Session(std::shared_ptr<const Chart> chart, Tree* tree, Session* parent, std::string sessionid,
          std::string invokeid, std::string trace_name);
  ~Session();

  /// Initial macrostep. `overrides` bind <data> ids to values passed by an invoking parent.
  void start(const std::vector<std::pair<std::string, Value>>* overrides = nullptr);
  /// Processes this session's queued events and then those of its children; true if anything ran.
  bool drive();
  /// False (the event dropped) when this session's queue holds Tree::max_pending events already.
  bool post_external(EventRec&& ev, StepCause cause);
  /// Events queued here or in a child session (work a step() at the same time would do).
  bool pending() const;
  void post_internal(EventRec&& ev);
  /// Delivers a due or undelayed send according to its target; false if the target is unreachable.
  bool deliver(TargetKind kind, const std::string& name, EventRec ev, StepCause cause);

  bool running() const { return running_; }
  bool finished() const { return finished_; }
  const std::optional<std::string>& done_state() const { return done_state_; }
  std::vector<std::string> configuration() const;
  bool is_active(std::string_view id) const;
  std::optional<Value> variable(std::string_view name) const;
  const Chart& chart() const { return *chart_; }
  const std::string& sessionid() const { return sessionid_; }

 private:
  struct Child {
    std::string invokeid;
    int state = -1;
    int invoke_index = 0;
    bool autoforward = false;
    const Invoke* inv = nullptr;
    std::unique_ptr<Session> session;
  };

  const State& st(int i) const { return m_.states[static_cast<size_t>(i)]; }
  const Transition& tr(int i) const { return m_.transitions[static_cast<size_t>(i)]; }
  bool is_desc(int a, int b) const { return b > a && b <= st(a).last_descendant; }

  void run_macrostep();                  // eventless + internal events to quiescence, then invokes
  void halt();                           // the instant's work budget is spent (Tree::halted)
  bool queue_to(Session* target, EventRec&& ev, StepCause cause);
  void process_external(StepCause cause);  // the event is in current_
  void begin_record(const EventRec* ev, StepCause cause);
  void end_record();
  void exit_interpreter();

  // Appendix D procedures.
  void select_transitions(const EventRec* ev);  // -> enabled_
  bool matches(const Transition& t, const std::string& name) const;
  bool cond_ok(const Transition& t);
  void remove_conflicting();
  int domain_of(int t);
  void effective_targets(int t, std::vector<int>& out);
  int lcca(int head, const std::vector<int>& rest);
  void microstep();
  void exit_states();
  void enter_states();
  void add_descendants(int s);
  void add_ancestors(int s, int ancestor);
  bool in_final(int s) const;
  void add_entry(int s);
  bool entry_contains_desc_of(int s) const;

  // Executable content.
  bool exec_block(const Block& b);
  void exec_action(const Action& a);
  void exec_action_inner(const Action& a);
  void exec_send(const Action& a);
  void exec_foreach(const Action& a);
  void raise_error(const char* name, const std::string& msg, const std::string& sendid = {},
                   const char* tag = nullptr, int line = 0, int col = 0);
  Value eval_params(const std::vector<Expr>& namelist, const std::vector<Param>& params, bool* any);
  Value content_value(const Content& c);
  Value done_data(int final_state);

  // Invocation.
  void start_invokes();
  void start_invoke(const Invoke& inv);
  void cancel_invokes(int state);
  Child* find_child(std::string_view invokeid);

  void init_data(int state, const std::vector<std::pair<std::string, Value>>* overrides);

  std::shared_ptr<const Chart> chart_;
  const Model& m_;
  Tree* tree_;
  Session* parent_;
  std::string sessionid_, invokeid_, trace_name_;
  std::unique_ptr<DataModel> dm_;
  std::vector<uint8_t> active_;
  std::vector<std::vector<int>> history_;
  std::vector<uint8_t> has_history_;
  std::vector<uint8_t> data_initialized_;
  Ring<EventRec> internal_;
  Ring<QueuedEvent> external_;
  EventRec current_;
  bool running_ = false, finished_ = false, started_ = false;
  std::optional<std::string> done_state_;
  std::vector<int> states_to_invoke_;
  std::vector<Child> children_;
  std::vector<std::string> cancelled_invokes_;
  uint64_t send_counter_ = 0, invoke_counter_ = 0;
  int microsteps_ = 0;
  uint64_t cut_serial_ = ~uint64_t{0};  // step() call in which the last livelock cut happened
  uint64_t http_reg_ = 0;                // BasicHTTP registration (0: none)
  std::string deliver_error_;               // why the last send could not be delivered (HTTP, queue full)

  // Scratch, reused so a steady-state step does not allocate.
  std::vector<int> enabled_, filtered_, targets_, tmp_targets_, entry_, default_entry_, exit_list_;
  std::vector<int> default_history_;  // per state: history transition whose content runs on entry
  std::vector<uint8_t> entry_mark_;

  MacrostepRecord rec_;
  bool tracing_ = false;
};

}  // namespace kestrel::hcsm::detail
