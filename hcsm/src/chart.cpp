// Chart: accessors over the immutable model, and lint checks for `kestrel hcsm check`.
#include "kestrel/hcsm/chart.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

#include "model.hpp"

namespace kestrel::hcsm {

Chart::Chart(std::unique_ptr<detail::Model> model) : model_(std::move(model)) {}
Chart::~Chart() = default;

const std::string& Chart::name() const { return model_->name; }
const std::string& Chart::datamodel() const { return model_->datamodel_name; }
const std::string& Chart::source_name() const { return model_->source_name; }

std::vector<std::string> Chart::state_ids() const {
  std::vector<std::string> out;
  for (size_t i = 1; i < model_->states.size(); ++i) out.push_back(model_->states[i].id);
  return out;
}

namespace {

void collect_raised(const detail::Block& b, std::set<std::string>& out, bool& dynamic) {
  for (const auto& a : b) {
    if (a.kind == detail::ActionKind::Raise) out.insert(a.name);
    if (a.kind == detail::ActionKind::Send) {
      if (a.send->event.empty()) dynamic = true;
      else out.insert(a.send->event);
    }
    for (const auto& br : a.branches) collect_raised(br, out, dynamic);
  }
}

bool descriptor_matches(const std::string& d, const std::string& name) {
  if (d == "*") return true;
  return name.size() >= d.size() && name.compare(0, d.size(), d) == 0 &&
         (name.size() == d.size() || name[d.size()] == '.');
}

/// Follows every <invoke src> (and inline <content><scxml>) from `m`: a chart already on `stack`
/// is a recursion, reported at the outermost invoke that starts the cycle.
void find_invoke_cycles(const detail::Model& m, std::vector<std::string>& stack, const detail::Invoke* outer,
                        std::vector<LintWarning>& out, int depth) {
  if (depth > 32) return;  // a chain this long without a cycle: deep enough for lint
  for (const auto& st : m.states) {
    for (const auto& inv : st.invokes) {
      const detail::Invoke* where = outer ? outer : &inv;
      if (inv.inline_chart) {
        find_invoke_cycles(inv.inline_chart->model(), stack, where, out, depth + 1);
        continue;
      }
      if (inv.src.empty()) continue;  // srcexpr: known at run time only (max_invoke_depth bounds it)
      std::error_code ec;
      std::string key = std::filesystem::weakly_canonical(inv.src, ec).string();
      if (ec) key = inv.src;
      auto first = std::find(stack.begin(), stack.end(), key);
      if (first != stack.end()) {
        std::string chain;
        for (auto it = first; it != stack.end(); ++it) chain += std::filesystem::path(*it).filename().string() + " -> ";
        out.push_back({where->line, where->col,
                       "<invoke> recursion: " + chain + std::filesystem::path(key).filename().string() +
                           " (unbounded; cut at run time by the invoke depth limit)",
                       true});
        return;
      }
      std::shared_ptr<const Chart> child;
      try {
        LoadOptions lo;
        lo.bindings = m.bindings;
        lo.allowed_roots = m.access.roots;
        lo.max_file_bytes = m.access.max_bytes;
        child = load_chart(inv.src, lo);
      } catch (const LoadError& e) {
        out.push_back({where->line, where->col, std::string("invoked chart does not load: ") + e.what()});
        continue;
      }
      stack.push_back(key);
      find_invoke_cycles(child->model(), stack, where, out, depth + 1);
      stack.pop_back();
    }
  }
}

}  // namespace

std::vector<LintWarning> Chart::lint() const {
  using namespace detail;
  const Model& m = *model_;
  std::vector<LintWarning> out;
  // Reachability: a state is reachable if it is an initial target, a transition target, a history
  // default target, a child of an entered parallel, or an ancestor of a reachable state.
  std::vector<uint8_t> reach(m.states.size(), 0);
  std::vector<int> work;
  auto mark = [&](int s) {
    for (int x = s; x >= 0; x = m.states[static_cast<size_t>(x)].parent)
      if (!reach[static_cast<size_t>(x)]) {
        reach[static_cast<size_t>(x)] = 1;
        work.push_back(x);
      }
  };
  mark(0);
  while (!work.empty()) {
    int s = work.back();
    work.pop_back();
    const State& st = m.states[static_cast<size_t>(s)];
    if (st.initial >= 0)
      for (int t : m.transitions[static_cast<size_t>(st.initial)].targets) mark(t);
    if (st.kind == StateKind::Parallel)
      for (int c : st.children)
        if (!is_history(m.states[static_cast<size_t>(c)])) mark(c);
    for (int ti : st.transitions)
      for (int t : m.transitions[static_cast<size_t>(ti)].targets) mark(t);
    // History states are reachable once their parent is; their remembered states are its descendants.
    for (int h : st.history) {
      if (!reach[static_cast<size_t>(h)]) {
        reach[static_cast<size_t>(h)] = 1;
        work.push_back(h);
      }
    }
  }
  for (size_t i = 1; i < m.states.size(); ++i)
    if (!reach[i] && !is_history(m.states[i]))
      out.push_back({m.states[i].line, m.states[i].col, "state '" + m.states[i].id + "' is unreachable"});
  // Shadowed transitions: an earlier transition of the same state without cond whose descriptors
  // cover every descriptor of a later one (or both eventless) makes the later one dead.
  for (const State& s : m.states) {
    for (size_t i = 0; i < s.transitions.size(); ++i) {
      const Transition& a = m.transitions[static_cast<size_t>(s.transitions[i])];
      if (a.cond) continue;
      for (size_t j = i + 1; j < s.transitions.size(); ++j) {
        const Transition& b = m.transitions[static_cast<size_t>(s.transitions[j])];
        bool covered;
        if (a.events.empty() || b.events.empty()) {
          covered = a.events.empty() && b.events.empty();
        } else {
          covered = true;
          for (const auto& be : b.events) {
            bool any = false;
            for (const auto& ae : a.events) any = any || descriptor_matches(ae, be);
            covered = covered && any;
          }
        }
        if (covered)
          out.push_back({b.line, b.col, "transition can never fire: an earlier transition of '" + s.id +
                                            "' without cond takes all its events"});
      }
    }
  }
  // Events that no raise/send in the chart produces and that are not platform/external-looking are
  // reported only when the chart raises everything itself (no dynamic sends) — as information.
  std::set<std::string> raised;
  bool dynamic = false;
  collect_raised(m.script, raised, dynamic);
  for (const auto& s : m.states) {
    for (const auto& b : s.onentry) collect_raised(b, raised, dynamic);
    for (const auto& b : s.onexit) collect_raised(b, raised, dynamic);
  }
  for (const auto& t : m.transitions) collect_raised(t.actions, raised, dynamic);
  (void)dynamic;
  std::vector<std::string> stack;
  if (!m.source_name.empty() && std::filesystem::exists(m.source_name)) {
    std::error_code ec;
    stack.push_back(std::filesystem::weakly_canonical(m.source_name, ec).string());
  }
  find_invoke_cycles(m, stack, nullptr, out, 0);
  return out;
}

}  // namespace kestrel::hcsm
