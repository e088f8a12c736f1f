// The loaded chart as the interpreter sees it: states in document order (index 0 is <scxml>),
// transitions, executable content trees and expressions. Built once by the loader, then immutable.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "kestrel/hcsm/chart.hpp"
#include "kestrel/hcsm/value.hpp"
#include "file_access.hpp"
#include "native/program.hpp"

namespace kestrel::hcsm::detail {

enum class DatamodelKind : uint8_t { Null, Ecmascript, Native };

enum class StateKind : uint8_t { Root, Atomic, Compound, Parallel, Final, HistoryShallow, HistoryDeep };

/// An expression or location as written. `native` indexes Model::native programs (kestrel datamodel).
struct Expr {
  std::string text;
  int line = 0, col = 0;
  int native = -1;
  bool present = false;
  explicit operator bool() const { return present; }
};

struct Param {
  std::string name;
  Expr expr;      // expr or location
  Expr location;
};

struct Content {
  bool present = false;
  Expr expr;
  std::string text;  // inline text or serialized XML children
  bool is_xml = false;
};

struct Action;
using Block = std::vector<Action>;

enum class ActionKind : uint8_t { Raise, Send, Cancel, Log, Assign, If, Foreach, Script };

struct SendSpec {
  std::string event, target, type, id, delay;
  Expr eventexpr, targetexpr, typeexpr, idlocation, delayexpr;
  std::vector<Expr> namelist;
  std::vector<Param> params;
  Content content;
};

struct Action {
  ActionKind kind{};
  int line = 0, col = 0;
  std::string name;       // raise event; log label; cancel sendid; foreach (unused)
  Expr expr;              // log expr; assign expr; cancel sendidexpr; script text; foreach array
  Expr location;          // assign location; foreach item
  Expr index;             // foreach index
  Content content;        // assign inline content
  std::unique_ptr<SendSpec> send;
  std::vector<Expr> conds;     // if: one per branch; a non-present Expr is <else>
  std::vector<Block> branches; // if branches / foreach body (branches[0])
};

struct DataDecl {
  std::string id;
  Expr expr;
  std::string src;     // resolved path
  std::string inline_text;
  bool has_inline = false;
  int line = 0, col = 0;
  int slot = -1;       // native datamodel variable slot
};

struct Invoke {
  std::string type, src, id;
  Expr typeexpr, srcexpr, idlocation;
  std::vector<Expr> namelist;
  std::vector<Param> params;
  Content content;
  std::shared_ptr<const Chart> inline_chart;  // <content><scxml>..</scxml></content>
  bool autoforward = false;
  Block finalize;
  int state = -1;
  int index_in_state = 0;
  int line = 0, col = 0;
};

struct Transition {
  int source = -1;
  std::vector<std::string> events;  // normalised descriptors ("*" or dotted tokens, no trailing .*)
  std::string event_text;
  Expr cond;
  std::vector<int> targets;
  bool internal = false;
  int domain = -2;  // transition domain when it does not depend on history (-1 targetless), else -2
  Block actions;
  int line = 0, col = 0;
};

struct DoneData {
  bool present = false;
  Content content;
  std::vector<Param> params;
};

struct State {
  std::string id;
  StateKind kind = StateKind::Atomic;
  int parent = -1;
  int depth = 0;
  int last_descendant = 0;        // descendants are (index, last_descendant]
  std::vector<int> children;      // child states (history included), document order
  std::vector<int> history;       // history children
  int initial = -1;               // transition index (compound: initial transition; history: default)
  std::vector<int> transitions;   // transition indices, document order
  std::vector<Block> onentry, onexit;
  std::vector<Invoke> invokes;
  std::vector<DataDecl> data;
  DoneData donedata;
  std::string done_event;         // "done.state.<parent id>" for finals
  int line = 0, col = 0;
};

struct Model {
  std::string name, datamodel_name, source_name;
  std::string base_dir;  // directory of the source file, for src= resolution
  DatamodelKind datamodel = DatamodelKind::Null;
  bool late_binding = false;
  std::vector<State> states;
  std::vector<Transition> transitions;
  Block script;  // top-level <script>
  native::Module native;  // compiled native expressions and variable table
  const HostBindings* bindings = nullptr;  // for charts invoked at run time from this one
  FileAccess access;                       // where src attributes may read, and how much
  bool any_eventless = false;  // some transition (not initial/history default) has no event
};

inline bool is_atomic(const State& s) {
  return s.kind == StateKind::Atomic || s.kind == StateKind::Final;
}
inline bool is_history(const State& s) {
  return s.kind == StateKind::HistoryShallow || s.kind == StateKind::HistoryDeep;
}
inline bool is_compound_or_root(const State& s) {
  return s.kind == StateKind::Compound || s.kind == StateKind::Root;
}

inline bool is_descendant(const Model& m, int a, int b) {
  return b > a && b <= m.states[static_cast<size_t>(a)].last_descendant;
}

/// Appendix D getTransitionDomain for transitions whose targets are not history states (-1 when
/// targetless, -2 when a target is a history state and the domain depends on the run).
inline int static_domain(const Model& m, const Transition& t) {
  if (t.targets.empty()) return -1;
  for (int s : t.targets)
    if (is_history(m.states[static_cast<size_t>(s)])) return -2;
  if (t.source == 0) return 0;
  if (t.internal && m.states[static_cast<size_t>(t.source)].kind == StateKind::Compound) {
    bool all = true;
    for (int s : t.targets) all = all && is_descendant(m, t.source, s);
    if (all) return t.source;
  }
  for (int anc = m.states[static_cast<size_t>(t.source)].parent; anc >= 0; anc = m.states[static_cast<size_t>(anc)].parent) {
    if (!is_compound_or_root(m.states[static_cast<size_t>(anc)])) continue;
    bool all = true;
    for (int s : t.targets) all = all && is_descendant(m, anc, s);
    if (all) return anc;
  }
  return 0;
}

}  // namespace kestrel::hcsm::detail
