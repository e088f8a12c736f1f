// DOT rendering. Clusters cannot be edge endpoints in DOT, so every compound state gets an invisible
// anchor node inside its cluster and edges to/from it use lhead/ltail (compound=true).
#include "kestrel/hcsm/dot.hpp"

#include <algorithm>
#include <sstream>

#include "model.hpp"

namespace kestrel::hcsm {
namespace {

using namespace detail;

std::string q(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o + "\"";
}

class Dot {
 public:
  Dot(const Model& m, const DotRun& run) : m_(m), run_(run) {}

  std::string render() {
    out_ << "digraph " << q(m_.name.empty() ? "scxml" : m_.name) << " {\n"
         << "  compound=true; rankdir=TB; node [shape=box, style=rounded, fontname=\"Helvetica\"];\n"
         << "  edge [fontname=\"Helvetica\", fontsize=10];\n"
         << "  \"__start\" [shape=point, width=0.15];\n";
    for (int c : m_.states[0].children) state(c, 1);
    const Transition& init = m_.transitions[static_cast<size_t>(m_.states[0].initial)];
    for (int t : init.targets) edge("__start", t, "", false);
    for (const Transition& t : m_.transitions) {
      const State& src = m_.states[static_cast<size_t>(t.source)];
      if (t.source == 0 || is_history(src)) continue;
      bool is_initial = src.initial >= 0 && &m_.transitions[static_cast<size_t>(src.initial)] == &t;
      if (is_initial) continue;
      std::string label = t.event_text;
      if (t.cond) label += (label.empty() ? "" : " ") + std::string("[") + t.cond.text + "]";
      if (t.targets.empty()) {
        int n = taken(t);
        out_ << "  " << q(node_of(t.source)) << " -> " << q(node_of(t.source)) << " [label="
             << q(n > 0 ? label + " (" + std::to_string(n) + "x)" : label) << ", style=dotted"
             << (n > 0 ? ", color=\"#2060c0\", fontcolor=\"#2060c0\", penwidth=2.5" : "") << tail(t.source) << "];\n";
        continue;
      }
      int n = taken(t);
      if (n > 0) label += " (" + std::to_string(n) + "x)";
      const char* bold = n > 0 ? ", color=\"#2060c0\", fontcolor=\"#2060c0\", penwidth=2.5" : "";
      for (int target : t.targets) {
        out_ << "  " << q(node_of(t.source)) << " -> " << q(node_of(target)) << " [label=" << q(label)
             << (t.internal ? ", style=dashed" : "") << bold << tail(t.source) << head(target) << "];\n";
      }
    }
    out_ << "}\n";
    return out_.str();
  }

 private:
  bool is_active(const std::string& id) const {
    return std::find(run_.active.begin(), run_.active.end(), id) != run_.active.end();
  }
  bool is_visited(const std::string& id) const {
    return std::find(run_.visited.begin(), run_.visited.end(), id) != run_.visited.end();
  }
  int taken(const Transition& t) const {
    if (run_.taken.empty()) return 0;
    std::vector<std::string> targets;
    for (int x : t.targets) targets.push_back(m_.states[static_cast<size_t>(x)].id);
    std::string key = dot_transition_key(m_.states[static_cast<size_t>(t.source)].id, targets, t.event_text);
    for (const auto& [k, n] : run_.taken)
      if (k == key) return n;
    return 0;
  }
  bool cluster(int s) const {
    auto k = m_.states[static_cast<size_t>(s)].kind;
    return k == StateKind::Compound || k == StateKind::Parallel;
  }
  std::string node_of(int s) const {
    return cluster(s) ? "__anchor_" + m_.states[static_cast<size_t>(s)].id : m_.states[static_cast<size_t>(s)].id;
  }
  std::string tail(int s) const { return cluster(s) ? ", ltail=" + q("cluster_" + m_.states[static_cast<size_t>(s)].id) : ""; }
  std::string head(int s) const { return cluster(s) ? ", lhead=" + q("cluster_" + m_.states[static_cast<size_t>(s)].id) : ""; }

  void edge(const std::string& from, int to, const std::string& label, bool dashed) {
    out_ << "  " << q(from) << " -> " << q(node_of(to)) << " [label=" << q(label) << (dashed ? ", style=dashed" : "")
         << head(to) << "];\n";
  }

  void state(int s, int indent) {
    const State& S = m_.states[static_cast<size_t>(s)];
    std::string pad(static_cast<size_t>(indent) * 2, ' ');
    if (cluster(s)) {
      bool any_active = false;
      for (int x = s + 1; x <= S.last_descendant; ++x) any_active = any_active || is_active(m_.states[static_cast<size_t>(x)].id);
      out_ << pad << "subgraph " << q("cluster_" + S.id) << " {\n"
           << pad << "  label=" << q(S.id + (S.kind == StateKind::Parallel ? " ||" : "")) << ";"
           << (S.kind == StateKind::Parallel ? " style=dashed;" : " style=rounded;")
           << (any_active ? " color=\"#d04020\"; penwidth=2;" : is_visited(S.id) ? " color=\"#2060c0\";" : "") << "\n"
           << pad << "  " << q(node_of(s)) << " [shape=point, style=invis, width=0];\n";
      if (S.kind == StateKind::Compound && S.initial >= 0) {
        std::string dot = "__init_" + S.id;
        out_ << pad << "  " << q(dot) << " [shape=point, width=0.1];\n";
        for (int t : m_.transitions[static_cast<size_t>(S.initial)].targets)
          out_ << pad << "  " << q(dot) << " -> " << q(node_of(t)) << (cluster(t) ? " [" + head(t).substr(2) + "]" : std::string()) << ";\n";
      }
      for (int c : S.children) state(c, indent + 1);
      out_ << pad << "}\n";
      return;
    }
    out_ << pad << q(S.id) << " [";
    switch (S.kind) {
      case StateKind::Final: out_ << "shape=doublecircle, style=\"\""; break;
      case StateKind::HistoryShallow: out_ << "shape=circle, label=\"H\""; break;
      case StateKind::HistoryDeep: out_ << "shape=circle, label=\"H*\""; break;
      default: out_ << "label=" << q(S.id); break;
    }
    if (is_active(S.id)) out_ << ", style=\"rounded,filled\", fillcolor=\"#f4a582\"";
    else if (is_visited(S.id)) out_ << ", style=\"rounded,filled\", fillcolor=\"#c6dbef\"";
    out_ << "];\n";
    if (is_history(S) && S.initial >= 0)
      for (int t : m_.transitions[static_cast<size_t>(S.initial)].targets)
        out_ << pad << q(S.id) << " -> " << q(node_of(t)) << " [style=dotted" << head(t) << "];\n";
  }

  const Model& m_;
  const DotRun& run_;
  std::ostringstream out_;
};

}  // namespace

std::string to_dot(const Chart& chart, const std::vector<std::string>& active) {
  DotRun run;
  run.active = active;
  return Dot(chart.model(), run).render();
}

std::string to_dot(const Chart& chart, const DotRun& run) { return Dot(chart.model(), run).render(); }

std::string dot_transition_key(const std::string& source, const std::vector<std::string>& targets,
                               const std::string& event) {
  std::string k = source + "|";
  for (size_t i = 0; i < targets.size(); ++i) k += (i ? " " : "") + targets[i];
  return k + "|" + event;
}

}  // namespace kestrel::hcsm
