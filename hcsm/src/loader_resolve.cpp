// SCXML loader, resolution and compilation: once every state exists, transition targets are resolved
// by id through a hash index, several targets of one transition are checked to be compatible (not in
// exclusive regions of one compound state), and for the native and null datamodels every expression,
// location and script is compiled once, with compile errors mapped to the expression's line:col. Part
// of the Builder declared in loader_builder.hpp.
#include <algorithm>

#include "kestrel/hcsm/bindings.hpp"
#include "loader_builder.hpp"

namespace kestrel::hcsm::detail::loader {

int Builder::find_state(std::string_view id) {
  if (state_index_size_ != m_->states.size()) {
    state_index_.clear();
    state_index_.reserve(m_->states.size());
    for (size_t i = m_->states.size(); i-- > 1;) state_index_[m_->states[i].id] = static_cast<int>(i);
    state_index_size_ = m_->states.size();
  }
  auto it = state_index_.find(std::string(id));
  return it == state_index_.end() ? -1 : it->second;
}

bool Builder::is_desc(int a, int b) const {  // b is a proper descendant of a
  return b > a && b <= m_->states[static_cast<size_t>(a)].last_descendant;
}

void Builder::resolve() {
  for (auto& p : pending_targets_) {
    Transition& t = m_->transitions[static_cast<size_t>(p.transition)];
    for (auto& id : p.ids) {
      int s = find_state(id);
      if (s < 0) fail_at(p.line, p.col, "no state with id '" + id + "'");
      t.targets.push_back(s);
    }
  }
  for (size_t i = 0; i < m_->states.size(); ++i) {
    const State& s = m_->states[i];
    if ((s.kind == StateKind::Compound || s.kind == StateKind::Root) && s.initial >= 0) {
      const Transition& t = m_->transitions[static_cast<size_t>(s.initial)];
      for (int x : t.targets)
        if (!is_desc(static_cast<int>(i), x))
          fail_at(t.line, t.col, "initial state '" + m_->states[static_cast<size_t>(x)].id +
                                     "' is not a descendant of '" + (s.id.empty() ? "<scxml>" : s.id) + "'");
      check_consistent(t);
    }
    if (is_history(s)) {
      const Transition& t = m_->transitions[static_cast<size_t>(s.initial)];
      for (int x : t.targets) {
        if (!is_desc(s.parent, x))
          fail_at(t.line, t.col, "history default target '" + m_->states[static_cast<size_t>(x)].id +
                                     "' must be a descendant of the history's parent");
      }
    }
  }
  for (const auto& t : m_->transitions) check_consistent(t);
  for (auto& t : m_->transitions) t.domain = static_domain(*m_, t);
  for (const auto& s : m_->states)
    for (int ti : s.transitions)
      if (m_->transitions[static_cast<size_t>(ti)].events.empty()) m_->any_eventless = true;
}

void Builder::check_consistent(const Transition& t) {
  for (size_t i = 0; i < t.targets.size(); ++i)
    for (size_t j = i + 1; j < t.targets.size(); ++j) {
      int a = t.targets[i], b = t.targets[j];
      if (a == b || is_desc(a, b) || is_desc(b, a)) {
        if (a == b) fail_at(t.line, t.col, "target listed twice");
        continue;
      }
      // LCA must be parallel for a legal configuration.
      int l = m_->states[static_cast<size_t>(a)].parent;
      while (l > 0 && !is_desc(l, b)) l = m_->states[static_cast<size_t>(l)].parent;
      if (m_->states[static_cast<size_t>(l)].kind != StateKind::Parallel)
        fail_at(t.line, t.col, "targets '" + m_->states[static_cast<size_t>(a)].id + "' and '" +
                                   m_->states[static_cast<size_t>(b)].id + "' cannot be active together");
    }
}

void Builder::compile(Expr& e, Kind k, native::Compiler& c) {
  if (!e.present) return;
  try {
    switch (k) {
      case Kind::Value:
      case Kind::Cond: e.native = c.expression(e.text); break;
      case Kind::Location: e.native = c.location(trim(e.text)); break;
      case Kind::Script: e.native = c.script(e.text); break;
    }
  } catch (const native::CompileError& err) {
    // Map the offset inside the expression to a column when the text is on one line.
    int line = e.line, col = e.col;
    std::string_view t = e.text;
    size_t off = std::min(err.offset, t.size());
    size_t nl = 0;
    for (size_t i = 0; i < off; ++i)
      if (t[i] == '\n') {
        ++nl;
        col = 1;
        line = e.line + static_cast<int>(nl);
      }
    if (nl > 0) {
      size_t last = t.rfind('\n', off ? off - 1 : 0);
      col = static_cast<int>(off - last);
    }
    fail_at(line, col, std::string("in expression '") + trim(e.text).substr(0, 60) + "': " + err.what());
  }
}

void Builder::compile_block(Block& b, native::Compiler& c) {
  for (Action& a : b) {
    switch (a.kind) {
      case ActionKind::Log: compile(a.expr, Kind::Value, c); break;
      case ActionKind::Assign:
        compile(a.location, Kind::Location, c);
        compile(a.expr, Kind::Value, c);
        break;
      case ActionKind::Script: compile(a.expr, Kind::Script, c); break;
      case ActionKind::Cancel: compile(a.expr, Kind::Value, c); break;
      case ActionKind::If:
        for (auto& e : a.conds) compile(e, Kind::Cond, c);
        for (auto& br : a.branches) compile_block(br, c);
        break;
      case ActionKind::Foreach:
        compile(a.expr, Kind::Value, c);
        compile(a.location, Kind::Location, c);
        compile(a.index, Kind::Location, c);
        compile_block(a.branches[0], c);
        break;
      case ActionKind::Send: {
        SendSpec& s = *a.send;
        for (Expr* e : {&s.eventexpr, &s.targetexpr, &s.typeexpr, &s.delayexpr}) compile(*e, Kind::Value, c);
        compile(s.idlocation, Kind::Location, c);
        for (auto& e : s.namelist) compile(e, Kind::Location, c);
        compile_params(s.params, c);
        compile(s.content.expr, Kind::Value, c);
        break;
      }
      case ActionKind::Raise: break;
    }
  }
}

void Builder::compile_params(std::vector<Param>& ps, native::Compiler& c) {
  for (auto& p : ps) {
    compile(p.expr, Kind::Value, c);
    compile(p.location, Kind::Location, c);
  }
}

void Builder::compile_all() {
  if (m_->datamodel == DatamodelKind::Ecmascript) return;
  native::Module& mod = m_->native;
  for (auto& s : m_->states)
    for (auto& d : s.data) {
      d.slot = static_cast<int>(mod.var_names.size());
      mod.var_names.push_back(d.id);
    }
  native::Compiler c(mod, m_->datamodel == DatamodelKind::Native ? opts_.bindings : nullptr,
                     [this](std::string_view id) { return find_state(id); });
  if (m_->datamodel == DatamodelKind::Null) {
    // The null datamodel has no variables; <data>/<assign>/<script> make no sense.
    for (auto& s : m_->states)
      if (!s.data.empty()) fail_at(s.data[0].line, s.data[0].col, "the null datamodel has no <data>");
  }
  compile_block(m_->script, c);
  for (auto& s : m_->states) {
    for (auto& d : s.data) compile(d.expr, Kind::Value, c);
    for (auto& b : s.onentry) compile_block(b, c);
    for (auto& b : s.onexit) compile_block(b, c);
    for (auto& inv : s.invokes) {
      compile(inv.typeexpr, Kind::Value, c);
      compile(inv.srcexpr, Kind::Value, c);
      compile(inv.idlocation, Kind::Location, c);
      for (auto& e : inv.namelist) compile(e, Kind::Location, c);
      compile_params(inv.params, c);
      compile(inv.content.expr, Kind::Value, c);
      compile_block(inv.finalize, c);
    }
    compile_params(s.donedata.params, c);
    compile(s.donedata.content.expr, Kind::Value, c);
  }
  for (auto& t : m_->transitions) {
    compile(t.cond, Kind::Cond, c);
    compile_block(t.actions, c);
  }
}

}  // namespace kestrel::hcsm::detail::loader
