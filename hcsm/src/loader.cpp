// SCXML loader, the document walk: pugixml document -> detail::Model. Reads <scxml> (datamodel,
// binding, version), then recursively its <state>/<parallel>/<final>/<history>/<initial> children,
// their <transition>s, <onentry>/<onexit> and <datamodel>, assigning document-order indices. Executable
// content and data are read in loader_content.cpp; targets are resolved and expressions compiled in
// loader_resolve.cpp (the Builder they share is declared in loader_builder.hpp). Every problem is a
// LoadError naming file:line:col.
#include <algorithm>
#include <functional>
#include <map>

#include "file_access.hpp"
#include "kestrel/hcsm/bindings.hpp"
#include "loader_builder.hpp"

namespace kestrel::hcsm {

LoadError::LoadError(std::string file_, int line_, int col_, const std::string& message_)
    : core::InputError(file_, line_, col_, message_), file(std::move(file_)), col(col_), message(message_) {}

namespace detail {
namespace loader {

std::string local_name(const char* n) {
  std::string_view s(n);
  auto c = s.find(':');
  return std::string(c == std::string_view::npos ? s : s.substr(c + 1));
}

std::string ns_of(pugi::xml_node n) {
  std::string_view name = n.name();
  auto c = name.find(':');
  std::string attr = c == std::string_view::npos ? "xmlns" : "xmlns:" + std::string(name.substr(0, c));
  for (pugi::xml_node p = n; p; p = p.parent()) {
    if (p.type() != pugi::node_element) continue;
    if (auto a = p.attribute(attr.c_str())) return a.value();
  }
  return c == std::string_view::npos ? kScxmlNs : "";
}

bool is_scxml_element(pugi::xml_node n) { return n.type() == pugi::node_element && ns_of(n) == kScxmlNs; }

std::vector<std::string> split_ws(std::string_view s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
    size_t j = i;
    while (j < s.size() && !std::isspace(static_cast<unsigned char>(s[j]))) ++j;
    if (j > i) out.emplace_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string trim(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

std::unique_ptr<Model> Builder::build(pugi::xml_node root) {
  m_ = std::make_unique<Model>();
  m_->source_name = file_;
  m_->base_dir = base_dir_;
  m_->bindings = opts_.bindings;
  m_->access = make_file_access(base_dir_, opts_.allowed_roots, opts_.max_file_bytes);
  if (!root || local_name(root.name()) != "scxml" || !is_scxml_element(root))
    fail(root ? root : pugi::xml_node(), "the root element must be <scxml> in namespace " + std::string(kScxmlNs));
  check_attrs(root, {"initial", "name", "version", "datamodel", "binding", "exmode"});
  m_->name = root.attribute("name").value();
  std::string dm = root.attribute("datamodel").value();
  if (dm.empty()) dm = "ecmascript";  // the platform default (as SCION and uSCXML)
  m_->datamodel_name = dm;
  if (dm == "null") m_->datamodel = DatamodelKind::Null;
  else if (dm == "ecmascript") m_->datamodel = DatamodelKind::Ecmascript;
  else if (dm == "kestrel" || dm == "native") m_->datamodel = DatamodelKind::Native;
  else fail(root, "unsupported datamodel '" + dm + "' (expected null, ecmascript or kestrel)");
  std::string binding = root.attribute("binding").value();
  if (!binding.empty() && binding != "early" && binding != "late")
    fail(root, "binding must be 'early' or 'late'");
  m_->late_binding = binding == "late";
  if (auto v = root.attribute("version"); v && std::string_view(v.value()) != "1.0")
    fail(root, "version must be 1.0");

  State r;
  r.kind = StateKind::Root;
  r.id = "";
  set_pos(r, root);
  m_->states.push_back(std::move(r));
  build_children(0, root);
  finish_state(0, root, root.attribute("initial"));
  resolve();
  compile_all();
  return std::move(m_);
}

void Builder::check_attrs(pugi::xml_node n, std::initializer_list<const char*> allowed) {
  for (auto a : n.attributes()) {
    std::string_view an = a.name();
    if (an == "xmlns" || an.find(':') != std::string_view::npos) continue;
    bool ok = false;
    for (const char* x : allowed) ok = ok || an == x;
    if (!ok) fail(n, "<" + local_name(n.name()) + "> has no attribute '" + std::string(an) + "'");
  }
}

Expr Builder::expr_attr(pugi::xml_node n, const char* attr) {
  Expr e;
  if (auto a = n.attribute(attr)) {
    e.present = true;
    e.text = a.value();
    set_pos(e, n);
  }
  return e;
}

void Builder::exclusive(pugi::xml_node n, const char* a, const char* b) {
  if (n.attribute(a) && n.attribute(b))
    fail(n, "<" + local_name(n.name()) + "> may not have both '" + a + "' and '" + b + "'");
}

int Builder::add_state(int parent, StateKind kind, pugi::xml_node n) {
  State s;
  s.kind = kind;
  s.parent = parent;
  s.depth = m_->states[static_cast<size_t>(parent)].depth + 1;
  set_pos(s, n);
  s.id = n.attribute("id").value();
  if (s.id.empty()) s.id = "_s" + std::to_string(m_->states.size());
  else if (!ids_.insert(s.id).second) fail(n, "duplicate state id '" + s.id + "'");
  m_->states.push_back(std::move(s));
  int idx = static_cast<int>(m_->states.size() - 1);
  m_->states[static_cast<size_t>(parent)].children.push_back(idx);
  return idx;
}

void Builder::build_children(int idx, pugi::xml_node node) {
  DepthGuard guard(*this, node);
  bool is_root = m_->states[static_cast<size_t>(idx)].kind == StateKind::Root;
  for (pugi::xml_node c : node.children()) {
    if (c.type() != pugi::node_element) {
      if (c.type() == pugi::node_pcdata && !trim(c.value()).empty())
        fail(node, "unexpected text inside <" + local_name(node.name()) + ">");
      continue;
    }
    if (!is_scxml_element(c)) continue;  // foreign namespace: ignored
    std::string ln = local_name(c.name());
    State* self = &m_->states[static_cast<size_t>(idx)];
    StateKind k = self->kind;
    auto child_state = [&](StateKind kind) {
      int ci = add_state(idx, kind, c);
      if (kind == StateKind::Final) {
        check_attrs(c, {"id"});
      } else if (kind == StateKind::Parallel) {
        check_attrs(c, {"id"});
      } else {
        check_attrs(c, {"id", "initial"});
      }
      build_children(ci, c);
      finish_state(ci, c, c.attribute("initial"));
    };
    if (ln == "state" && k != StateKind::Final) child_state(StateKind::Atomic);
    else if (ln == "parallel" && k != StateKind::Final) child_state(StateKind::Parallel);
    else if (ln == "final" && k != StateKind::Parallel) child_state(StateKind::Final);
    else if (ln == "history" && !is_root && k != StateKind::Final) {
      check_attrs(c, {"id", "type"});
      std::string type = c.attribute("type").value();
      if (!type.empty() && type != "shallow" && type != "deep")
        fail(c, "history type must be 'shallow' or 'deep'");
      int hi = add_state(idx, type == "deep" ? StateKind::HistoryDeep : StateKind::HistoryShallow, c);
      m_->states[static_cast<size_t>(idx)].history.push_back(hi);
      int n_tr = 0;
      for (pugi::xml_node t : c.children()) {
        if (t.type() != pugi::node_element || !is_scxml_element(t)) continue;
        if (local_name(t.name()) != "transition") fail(t, "<history> may contain only one <transition>");
        if (++n_tr > 1) fail(t, "<history> may contain only one <transition>");
        if (t.attribute("event") || t.attribute("cond")) fail(t, "a history transition has no event or cond");
        if (!t.attribute("target")) fail(t, "a history transition needs a target");
        m_->states[static_cast<size_t>(hi)].initial = add_transition(hi, t);
      }
      if (n_tr == 0) fail(c, "<history> needs one <transition> naming its default states");
      m_->states[static_cast<size_t>(hi)].last_descendant = hi;
    } else if (ln == "initial" && k != StateKind::Root && k != StateKind::Parallel && k != StateKind::Final) {
      check_attrs(c, {});
      if (node.attribute("initial")) fail(c, "a state may not have both an initial attribute and <initial>");
      if (self->initial >= 0) fail(c, "only one <initial> per state");
      int n_tr = 0;
      for (pugi::xml_node t : c.children()) {
        if (t.type() != pugi::node_element || !is_scxml_element(t)) continue;
        if (local_name(t.name()) != "transition" || ++n_tr > 1)
          fail(t, "<initial> must contain exactly one <transition>");
        if (t.attribute("event") || t.attribute("cond")) fail(t, "an initial transition has no event or cond");
        if (!t.attribute("target")) fail(t, "an initial transition needs a target");
        int ti = add_transition(idx, t);
        m_->states[static_cast<size_t>(idx)].initial = ti;
      }
      if (n_tr == 0) fail(c, "<initial> must contain exactly one <transition>");
    } else if (ln == "transition" && k != StateKind::Final) {
      // Under <scxml> this is an extension (SCION accepts it): a transition of the root, always a
      // candidate, never exiting anything unless it has targets.
      int ti = add_transition(idx, c);
      m_->states[static_cast<size_t>(idx)].transitions.push_back(ti);
    } else if ((ln == "onentry" || ln == "onexit") && !is_root) {
      check_attrs(c, {});
      Block b = build_block(c);
      State& s = m_->states[static_cast<size_t>(idx)];
      (ln == "onentry" ? s.onentry : s.onexit).push_back(std::move(b));
    } else if (ln == "datamodel" && k != StateKind::Final) {
      check_attrs(c, {});
      for (pugi::xml_node d : c.children()) {
        if (d.type() != pugi::node_element || !is_scxml_element(d)) continue;
        if (local_name(d.name()) != "data") fail(d, "<datamodel> may contain only <data>");
        m_->states[static_cast<size_t>(idx)].data.push_back(build_data(d));
      }
    } else if (ln == "invoke" && !is_root && k != StateKind::Final) {
      Invoke inv = build_invoke(c);
      State& s = m_->states[static_cast<size_t>(idx)];
      inv.state = idx;
      inv.index_in_state = static_cast<int>(s.invokes.size());
      s.invokes.push_back(std::move(inv));
    } else if (ln == "script" && is_root) {
      m_->script.push_back(build_action(c));
    } else if (ln == "donedata" && k == StateKind::Final) {
      check_attrs(c, {});
      DoneData dd;
      dd.present = true;
      for (pugi::xml_node p : c.children()) {
        if (p.type() != pugi::node_element || !is_scxml_element(p)) continue;
        std::string pn = local_name(p.name());
        if (pn == "content") {
          if (dd.content.present || !dd.params.empty()) fail(p, "<donedata> holds one <content> or <param>s");
          dd.content = build_content(p);
        } else if (pn == "param") {
          if (dd.content.present) fail(p, "<donedata> holds one <content> or <param>s");
          dd.params.push_back(build_param(p));
        } else {
          fail(p, "<donedata> may contain only <content> or <param>");
        }
      }
      m_->states[static_cast<size_t>(idx)].donedata = std::move(dd);
    } else {
      fail(c, "<" + ln + "> is not allowed inside <" + local_name(node.name()) + ">");
    }
  }
}

void Builder::finish_state(int idx, pugi::xml_node n, pugi::xml_attribute initial_attr) {
  State& s = m_->states[static_cast<size_t>(idx)];
  bool has_child_states = false;
  for (int c : s.children)
    if (!is_history(m_->states[static_cast<size_t>(c)])) has_child_states = true;
  if (s.kind == StateKind::Atomic && has_child_states) s.kind = StateKind::Compound;
  if (s.kind == StateKind::Atomic && (initial_attr || s.initial >= 0))
    fail(n, "an atomic state has no initial state");
  if (s.kind == StateKind::Atomic && !s.history.empty()) fail(n, "<history> needs a compound or parallel parent");
  if (s.kind == StateKind::Root && !has_child_states) fail(n, "<scxml> needs at least one state");
  if ((s.kind == StateKind::Compound || s.kind == StateKind::Root) && s.initial < 0) {
    Transition t;
    t.source = idx;
    set_pos(t, n);
    if (initial_attr) {
      pending_targets_.push_back({static_cast<int>(m_->transitions.size()), split_ws(initial_attr.value()), t.line, t.col});
      if (split_ws(initial_attr.value()).empty()) fail(n, "empty initial attribute");
    } else {
      for (int c : s.children)
        if (!is_history(m_->states[static_cast<size_t>(c)])) {
          t.targets.push_back(c);
          break;
        }
    }
    m_->transitions.push_back(std::move(t));
    m_->states[static_cast<size_t>(idx)].initial = static_cast<int>(m_->transitions.size() - 1);
  }
  State& s2 = m_->states[static_cast<size_t>(idx)];
  s2.last_descendant = static_cast<int>(m_->states.size() - 1);
  if (s2.kind == StateKind::Final && s2.parent >= 0)
    s2.done_event = "done.state." + m_->states[static_cast<size_t>(s2.parent)].id;
}

int Builder::add_transition(int source, pugi::xml_node t) {
  check_attrs(t, {"event", "cond", "target", "type"});
  Transition tr;
  tr.source = source;
  set_pos(tr, t);
  tr.event_text = t.attribute("event").value();
  for (auto& d : split_ws(tr.event_text)) {
    std::string x = d;
    if (x == ".*") x = "*";
    if (x.size() >= 2 && x.compare(x.size() - 2, 2, ".*") == 0) x.resize(x.size() - 2);
    if (x.size() > 1 && x.back() == '.') x.pop_back();
    if (x.empty()) fail(t, "bad event descriptor '" + d + "'");
    tr.events.push_back(x);
  }
  if (t.attribute("event") && tr.events.empty()) fail(t, "empty event attribute");
  tr.cond = expr_attr(t, "cond");
  std::string type = t.attribute("type").value();
  if (!type.empty() && type != "internal" && type != "external")
    fail(t, "transition type must be 'internal' or 'external'");
  tr.internal = type == "internal";
  tr.actions = build_block(t);
  int ti = static_cast<int>(m_->transitions.size());
  if (auto a = t.attribute("target")) {
    auto ids = split_ws(a.value());
    if (ids.empty()) fail(t, "empty target attribute");
    pending_targets_.push_back({ti, ids, tr.line, tr.col});
  }
  m_->transitions.push_back(std::move(tr));
  return ti;
}

}  // namespace loader

namespace {


std::shared_ptr<const Chart> load(std::string_view xml, std::string source_name, std::string base_dir,
                                  const LoadOptions& opts) {
  pugi::xml_document doc;
  pugi::xml_parse_result r =
      doc.load_buffer(xml.data(), xml.size(), pugi::parse_default | pugi::parse_ws_pcdata_single, pugi::encoding_utf8);
  loader::Positions pos(xml);
  if (!r) {
    auto [l, c] = pos.at(r.offset);
    throw LoadError(source_name, l, c, std::string("XML: ") + r.description());
  }
  loader::Builder b(source_name, xml, std::move(base_dir), opts);
  return std::make_shared<const Chart>(b.build(doc.document_element()));
}

}  // namespace
}  // namespace detail

std::shared_ptr<const Chart> load_chart(const std::filesystem::path& file, const LoadOptions& opts) {
  std::string text;
  try {
    text = detail::read_bounded(file, opts.max_file_bytes);
  } catch (const std::runtime_error& e) {
    throw LoadError(file.string(), 0, 0, e.what());
  }
  return detail::load(text, file.string(), file.parent_path().string(), opts);
}

std::shared_ptr<const Chart> load_chart_text(std::string_view xml, std::string source_name,
                                             const LoadOptions& opts) {
  std::string base;
  if (!source_name.empty()) base = std::filesystem::path(source_name).parent_path().string();
  return detail::load(xml, std::move(source_name), std::move(base), opts);
}

}  // namespace kestrel::hcsm
