// Interpreter: the public face of a session tree. Owns the Tree (clock, timers), the top session and
// the thread-safe inbox of external events.
#include "kestrel/hcsm/interpreter.hpp"

#include <mutex>

#include "kestrel/hcsm/http.hpp"
#include "session.hpp"

namespace kestrel::hcsm {
namespace detail {

class Root {
 public:
  Root(std::shared_ptr<const Chart> chart, const InterpreterOptions& o) {
    tree.trace = o.trace;
    tree.log = o.log;
    tree.microstep_limit = o.microstep_limit > 0 ? o.microstep_limit : 1;
    macrostep_limit = o.macrostep_limit > 0 ? o.macrostep_limit : 1;
    if (o.http) tree.http = &o.http->link();
    tree.script_budget = o.script_budget;
    tree.script_memory_bytes = o.script_memory_bytes;
    tree.max_invoke_depth = o.max_invoke_depth;
    tree.instant_limit = o.instant_microstep_limit > 0 ? o.instant_microstep_limit : 1;
    session = std::make_unique<Session>(std::move(chart), &tree, nullptr, "1", "", "");
    tree.top = session.get();
  }
  Tree tree;
  std::unique_ptr<Session> session;
  long macrostep_limit = 100000;
};

}  // namespace detail

Interpreter::Interpreter(std::shared_ptr<const Chart> chart, InterpreterOptions options)
    : root_(std::make_unique<detail::Root>(std::move(chart), options)) {}

Interpreter::~Interpreter() = default;

void Interpreter::start(Time now) {
  root_->tree.advance(now);
  root_->tree.budget = root_->macrostep_limit;
  root_->session->start();
  step(now);
}

void Interpreter::enqueue(Event e) {
  root_->tree.inbox.push_with([&](detail::Inbox::Item& it) {
    it.sessionid.clear();  // the top-level session
    it.network = false;
    it.ev.name = std::move(e.name);
    it.ev.data = std::move(e.data);
    it.ev.type = detail::EventType::External;
  });
}

void Interpreter::step(Time now) {
  detail::Root& r = *root_;
  detail::Tree& t = r.tree;
  if (now < t.now) now = t.now;  // time never runs backwards
  t.budget = r.macrostep_limit;
  ++t.step_serial;
  for (;;) {
    if (t.budget <= 0) break;  // the rest stays queued for the next step()
    if (r.session->drive()) continue;
    if (!t.halted.empty()) break;
    if (!t.timers.empty() && t.first_timer().due <= now) {
      detail::Timer timer = t.pop_timer();
      t.advance(timer.due);
      detail::Session* owner = timer.owner;
      if (!owner->deliver(timer.target, timer.target_name, std::move(timer.event), StepCause::Timer)) {
        // Unreachable target when due: error.communication in the sending session.
        detail::EventRec e;
        e.name = "error.communication";
        e.type = detail::EventType::Platform;
        e.sendid = timer.sendid;
        owner->post_internal(std::move(e));
      }
      continue;
    }
    // Nothing is left at an earlier time: the inbox is taken in at `now`.
    t.advance(now);
    if (t.drain_inbox()) continue;
    break;
  }
  t.advance(now);
}

bool Interpreter::finished() const { return root_->session->finished(); }
std::optional<std::string> Interpreter::done_state() const { return root_->session->done_state(); }
std::vector<std::string> Interpreter::configuration() const { return root_->session->configuration(); }
bool Interpreter::is_active(std::string_view id) const { return root_->session->is_active(id); }
std::optional<Time> Interpreter::next_timer() const {
  if (root_->tree.timers.empty()) return std::nullopt;
  return root_->tree.first_timer().due;
}
const std::string& Interpreter::halted() const { return root_->tree.halted; }
bool Interpreter::busy() const { return root_->tree.halted.empty() && root_->session->pending(); }
std::optional<Value> Interpreter::variable(std::string_view name) const { return root_->session->variable(name); }
const Chart& Interpreter::chart() const { return root_->session->chart(); }

}  // namespace kestrel::hcsm
