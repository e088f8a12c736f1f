// SCXML loader: pugixml document -> validated detail::Model. Every problem is a LoadError naming
// file:line:col. Native/null datamodel expressions are compiled here, once.
#include <pugixml.hpp>

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <unordered_map>
#include <sstream>

#include "kestrel/hcsm/bindings.hpp"
#include "file_access.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "model.hpp"
#include "native/compiler.hpp"

namespace kestrel::hcsm {

LoadError::LoadError(std::string file_, int line_, int col_, const std::string& message_)
    : core::InputError(file_, line_, col_, message_), file(std::move(file_)), col(col_), message(message_) {}

namespace detail {
namespace {

constexpr const char* kScxmlNs = "http://www.w3.org/2005/07/scxml";

/// Maps byte offsets of the source text to 1-based line:col.
class Positions {
 public:
  explicit Positions(std::string_view text) {
    starts_.push_back(0);
    for (size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') starts_.push_back(i + 1);
  }
  std::pair<int, int> at(ptrdiff_t off) const {
    if (off < 0) return {0, 0};
    auto it = std::upper_bound(starts_.begin(), starts_.end(), static_cast<size_t>(off));
    size_t line = static_cast<size_t>(it - starts_.begin());
    return {static_cast<int>(line), static_cast<int>(static_cast<size_t>(off) - starts_[line - 1] + 1)};
  }

 private:
  std::vector<size_t> starts_;
};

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


class Builder {
 public:
  Builder(std::string file, std::string_view text, std::string base_dir, const LoadOptions& opts)
      : file_(std::move(file)), pos_(text), base_dir_(std::move(base_dir)), opts_(opts) {}

  std::unique_ptr<Model> build(pugi::xml_node root) {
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

 private:
  [[noreturn]] void fail(pugi::xml_node n, const std::string& msg) {
    auto [l, c] = n ? pos_.at(n.offset_debug()) : std::pair<int, int>{1, 1};
    throw LoadError(file_, l, c, msg);
  }
  [[noreturn]] void fail_at(int line, int col, const std::string& msg) { throw LoadError(file_, line, col, msg); }

  template <class T>
  void set_pos(T& t, pugi::xml_node n) {
    auto [l, c] = pos_.at(n.offset_debug());
    t.line = l;
    t.col = c;
  }

  void check_attrs(pugi::xml_node n, std::initializer_list<const char*> allowed) {
    for (auto a : n.attributes()) {
      std::string_view an = a.name();
      if (an == "xmlns" || an.find(':') != std::string_view::npos) continue;
      bool ok = false;
      for (const char* x : allowed) ok = ok || an == x;
      if (!ok) fail(n, "<" + local_name(n.name()) + "> has no attribute '" + std::string(an) + "'");
    }
  }

  Expr expr_attr(pugi::xml_node n, const char* attr) {
    Expr e;
    if (auto a = n.attribute(attr)) {
      e.present = true;
      e.text = a.value();
      set_pos(e, n);
    }
    return e;
  }

  void exclusive(pugi::xml_node n, const char* a, const char* b) {
    if (n.attribute(a) && n.attribute(b))
      fail(n, "<" + local_name(n.name()) + "> may not have both '" + a + "' and '" + b + "'");
  }

  int add_state(int parent, StateKind kind, pugi::xml_node n) {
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

  /// Guards the recursive descent against absurdly deep documents (stack exhaustion).
  struct DepthGuard {
    DepthGuard(Builder& b, pugi::xml_node n) : b_(b) {
      if (++b_.depth_ > kMaxDepth) b_.fail(n, "elements nested deeper than " + std::to_string(kMaxDepth));
    }
    ~DepthGuard() { --b_.depth_; }
    Builder& b_;
  };
  static constexpr int kMaxDepth = 200;

  void build_children(int idx, pugi::xml_node node) {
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

  void finish_state(int idx, pugi::xml_node n, pugi::xml_attribute initial_attr) {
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

  int add_transition(int source, pugi::xml_node t) {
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

  DataDecl build_data(pugi::xml_node d) {
    check_attrs(d, {"id", "src", "expr"});
    DataDecl dd;
    set_pos(dd, d);
    dd.id = d.attribute("id").value();
    if (dd.id.empty()) fail(d, "<data> needs an id");
    if (!data_ids_.insert(dd.id).second) fail(d, "duplicate data id '" + dd.id + "'");
    dd.expr = expr_attr(d, "expr");
    int specs = (d.attribute("src") ? 1 : 0) + (d.attribute("expr") ? 1 : 0) + (has_content(d) ? 1 : 0);
    if (specs > 1) fail(d, "<data> takes at most one of src, expr or content");
    if (auto s = d.attribute("src")) dd.src = resolve_src(d, s.value());
    if (has_content(d)) {
      dd.has_inline = true;
      dd.inline_text = inner_text(d);
    }
    return dd;
  }

  bool has_content(pugi::xml_node n) {
    for (pugi::xml_node c : n.children()) {
      if (c.type() == pugi::node_element) return true;
      if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) && !trim(c.value()).empty()) return true;
    }
    return false;
  }

  std::string inner_text(pugi::xml_node n) {
    bool xml = false;
    for (pugi::xml_node c : n.children()) xml = xml || c.type() == pugi::node_element;
    if (!xml) {
      std::string s;
      for (pugi::xml_node c : n.children())
        if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) s += c.value();
      return s;
    }
    std::ostringstream ss;
    for (pugi::xml_node c : n.children()) c.print(ss, "", pugi::format_raw);
    return ss.str();
  }

  /// The file a src attribute names, checked to lie inside the folders the chart may read.
  std::string resolve_src(pugi::xml_node n, std::string s) {
    std::filesystem::path p = resolve_ref(std::move(s), base_dir_);
    try {
      check_inside(m_->access, p);
    } catch (const std::runtime_error& e) {
      fail(n, e.what());
    }
    return p.string();
  }

  Content build_content(pugi::xml_node c) {
    check_attrs(c, {"expr"});
    Content ct;
    ct.present = true;
    ct.expr = expr_attr(c, "expr");
    if (ct.expr && has_content(c)) fail(c, "<content> has either expr or children");
    for (pugi::xml_node x : c.children()) ct.is_xml = ct.is_xml || x.type() == pugi::node_element;
    ct.text = inner_text(c);
    return ct;
  }

  Param build_param(pugi::xml_node p) {
    check_attrs(p, {"name", "expr", "location"});
    exclusive(p, "expr", "location");
    Param pr;
    pr.name = p.attribute("name").value();
    if (pr.name.empty()) fail(p, "<param> needs a name");
    pr.expr = expr_attr(p, "expr");
    pr.location = expr_attr(p, "location");
    if (!pr.expr && !pr.location) fail(p, "<param> needs expr or location");
    return pr;
  }

  std::vector<Expr> namelist(pugi::xml_node n) {
    std::vector<Expr> out;
    Expr base = expr_attr(n, "namelist");
    for (auto& id : split_ws(base.text)) {
      Expr e = base;
      e.text = id;
      out.push_back(e);
    }
    return out;
  }

  Invoke build_invoke(pugi::xml_node n) {
    check_attrs(n, {"type", "typeexpr", "src", "srcexpr", "id", "idlocation", "namelist", "autoforward"});
    exclusive(n, "type", "typeexpr");
    exclusive(n, "src", "srcexpr");
    exclusive(n, "id", "idlocation");
    Invoke inv;
    set_pos(inv, n);
    inv.type = n.attribute("type").value();
    inv.typeexpr = expr_attr(n, "typeexpr");
    if (n.attribute("src")) inv.src = resolve_src(n, n.attribute("src").value());
    inv.srcexpr = expr_attr(n, "srcexpr");
    inv.id = n.attribute("id").value();
    inv.idlocation = expr_attr(n, "idlocation");
    inv.namelist = namelist(n);
    std::string af = n.attribute("autoforward").value();
    if (!af.empty() && af != "true" && af != "false") fail(n, "autoforward must be true or false");
    inv.autoforward = af == "true";
    if (!inv.type.empty()) {
      std::string t = inv.type;
      if (t != "scxml" && t != "http://www.w3.org/TR/scxml/" && t != "http://www.w3.org/TR/scxml" &&
          t != "http://www.w3.org/TR/scxml/#SCXMLEventProcessor")
        fail(n, "unsupported invoke type '" + t + "' (this interpreter invokes SCXML sessions)");
    }
    for (pugi::xml_node c : n.children()) {
      if (c.type() != pugi::node_element || !is_scxml_element(c)) continue;
      std::string cn = local_name(c.name());
      if (cn == "param") inv.params.push_back(build_param(c));
      else if (cn == "finalize") {
        check_attrs(c, {});
        inv.finalize = build_block(c);
      } else if (cn == "content") {
        if (inv.content.present) fail(c, "only one <content> per <invoke>");
        inv.content = build_content(c);
        pugi::xml_node child;
        for (pugi::xml_node x : c.children())
          if (x.type() == pugi::node_element) child = x;
        if (child && local_name(child.name()) == "scxml") {
          Builder sub(file_, "", base_dir_, opts_);
          sub.pos_ = pos_;
          inv.inline_chart = std::make_shared<const Chart>(sub.build(child));
        }
      } else {
        fail(c, "<" + cn + "> is not allowed inside <invoke>");
      }
    }
    if ((inv.src.size() || inv.srcexpr) && inv.content.present) fail(n, "<invoke> has src or <content>, not both");
    if (!inv.namelist.empty() && !inv.params.empty()) fail(n, "<invoke> has namelist or <param>, not both");
    return inv;
  }

  Block build_block(pugi::xml_node n) {
    Block b;
    for (pugi::xml_node c : n.children()) {
      if (c.type() == pugi::node_pcdata && !trim(c.value()).empty())
        fail(n, "unexpected text inside <" + local_name(n.name()) + ">");
      if (c.type() != pugi::node_element || !is_scxml_element(c)) continue;
      b.push_back(build_action(c));
    }
    return b;
  }

  Action build_action(pugi::xml_node c) {
    DepthGuard guard(*this, c);
    std::string ln = local_name(c.name());
    Action a;
    set_pos(a, c);
    if (ln == "raise") {
      check_attrs(c, {"event"});
      a.kind = ActionKind::Raise;
      a.name = c.attribute("event").value();
      if (a.name.empty()) fail(c, "<raise> needs an event");
    } else if (ln == "log") {
      check_attrs(c, {"label", "expr"});
      a.kind = ActionKind::Log;
      a.name = c.attribute("label").value();
      a.expr = expr_attr(c, "expr");
    } else if (ln == "assign") {
      check_attrs(c, {"location", "expr"});
      a.kind = ActionKind::Assign;
      a.location = expr_attr(c, "location");
      if (!a.location) fail(c, "<assign> needs a location");
      a.expr = expr_attr(c, "expr");
      if (a.expr && has_content(c)) fail(c, "<assign> has expr or content, not both");
      if (!a.expr) {
        a.content.present = true;
        a.content.text = inner_text(c);
      }
    } else if (ln == "script") {
      check_attrs(c, {"src"});
      a.kind = ActionKind::Script;
      a.expr.present = true;
      set_pos(a.expr, c);
      if (auto s = c.attribute("src")) {
        if (has_content(c)) fail(c, "<script> has src or content, not both");
        std::string file = resolve_src(c, s.value());
        try {
          a.expr.text = read_bounded(file, m_->access.max_bytes);
        } catch (const std::runtime_error& e) {
          fail(c, "cannot read script: " + std::string(e.what()));
        }
      } else {
        a.expr.text = inner_text(c);
        // Point positions at the text itself.
        for (pugi::xml_node x : c.children())
          if (x.type() == pugi::node_pcdata || x.type() == pugi::node_cdata) {
            set_pos(a.expr, x);
            break;
          }
      }
    } else if (ln == "cancel") {
      check_attrs(c, {"sendid", "sendidexpr"});
      exclusive(c, "sendid", "sendidexpr");
      a.kind = ActionKind::Cancel;
      a.name = c.attribute("sendid").value();
      a.expr = expr_attr(c, "sendidexpr");
      if (a.name.empty() && !a.expr) fail(c, "<cancel> needs sendid or sendidexpr");
    } else if (ln == "if") {
      check_attrs(c, {"cond"});
      a.kind = ActionKind::If;
      Expr cond = expr_attr(c, "cond");
      if (!cond) fail(c, "<if> needs a cond");
      a.conds.push_back(cond);
      a.branches.emplace_back();
      bool seen_else = false;
      for (pugi::xml_node x : c.children()) {
        if (x.type() == pugi::node_pcdata && !trim(x.value()).empty()) fail(c, "unexpected text inside <if>");
        if (x.type() != pugi::node_element || !is_scxml_element(x)) continue;
        std::string xn = local_name(x.name());
        if (xn == "elseif") {
          check_attrs(x, {"cond"});
          if (seen_else) fail(x, "<elseif> after <else>");
          Expr e = expr_attr(x, "cond");
          if (!e) fail(x, "<elseif> needs a cond");
          a.conds.push_back(e);
          a.branches.emplace_back();
        } else if (xn == "else") {
          check_attrs(x, {});
          if (seen_else) fail(x, "only one <else>");
          seen_else = true;
          a.conds.push_back(Expr{});
          a.branches.emplace_back();
        } else {
          a.branches.back().push_back(build_action(x));
        }
      }
    } else if (ln == "foreach") {
      check_attrs(c, {"array", "item", "index"});
      a.kind = ActionKind::Foreach;
      a.expr = expr_attr(c, "array");
      a.location = expr_attr(c, "item");
      a.index = expr_attr(c, "index");
      if (!a.expr || !a.location) fail(c, "<foreach> needs array and item");
      a.branches.push_back(build_block(c));
    } else if (ln == "send") {
      check_attrs(c, {"event", "eventexpr", "target", "targetexpr", "type", "typeexpr", "id", "idlocation",
                      "delay", "delayexpr", "namelist"});
      exclusive(c, "event", "eventexpr");
      exclusive(c, "target", "targetexpr");
      exclusive(c, "type", "typeexpr");
      exclusive(c, "id", "idlocation");
      exclusive(c, "delay", "delayexpr");
      a.kind = ActionKind::Send;
      auto s = std::make_unique<SendSpec>();
      s->event = c.attribute("event").value();
      s->eventexpr = expr_attr(c, "eventexpr");
      s->target = c.attribute("target").value();
      s->targetexpr = expr_attr(c, "targetexpr");
      s->type = c.attribute("type").value();
      s->typeexpr = expr_attr(c, "typeexpr");
      s->id = c.attribute("id").value();
      s->idlocation = expr_attr(c, "idlocation");
      s->delay = c.attribute("delay").value();
      s->delayexpr = expr_attr(c, "delayexpr");
      s->namelist = namelist(c);
      for (pugi::xml_node x : c.children()) {
        if (x.type() != pugi::node_element || !is_scxml_element(x)) continue;
        std::string xn = local_name(x.name());
        if (xn == "param") s->params.push_back(build_param(x));
        else if (xn == "content") {
          if (s->content.present) fail(x, "only one <content> per <send>");
          s->content = build_content(x);
        } else {
          fail(x, "<" + xn + "> is not allowed inside <send>");
        }
      }
      if (s->content.present && (!s->namelist.empty() || !s->params.empty()))
        fail(c, "<send> has <content> or namelist/<param>, not both");
      // <content> together with event/eventexpr is tolerated (many engines allow it).
      // Spec 6.2: event/eventexpr is required for the SCXML processor; other types (BasicHTTP names
      // the event after the HTTP method) and a typeexpr may go without.
      bool scxml_type = !s->typeexpr && (s->type.empty() || s->type == "scxml" ||
                                         s->type == "http://www.w3.org/TR/scxml/#SCXMLEventProcessor");
      if (!c.attribute("event") && !s->eventexpr && !s->content.present && scxml_type)
        fail(c, "<send> needs event or eventexpr");
      // Delayed sends to #_internal are tolerated: delivered to the internal queue when due.
      a.send = std::move(s);
    } else {
      fail(c, "<" + ln + "> is not executable content");
    }
    return a;
  }

  struct PendingTargets {
    int transition;
    std::vector<std::string> ids;
    int line, col;
  };

  /// State index by id through a hash index (built once all states exist, rebuilt if more were
  /// added): a linear scan here made loading a flat chart of n states O(n^2) (200k states: > 20 s).
  int find_state(std::string_view id) {
    if (state_index_size_ != m_->states.size()) {
      state_index_.clear();
      state_index_.reserve(m_->states.size());
      for (size_t i = m_->states.size(); i-- > 1;) state_index_[m_->states[i].id] = static_cast<int>(i);
      state_index_size_ = m_->states.size();
    }
    auto it = state_index_.find(std::string(id));
    return it == state_index_.end() ? -1 : it->second;
  }

  bool is_desc(int a, int b) const {  // b is a proper descendant of a
    return b > a && b <= m_->states[static_cast<size_t>(a)].last_descendant;
  }

  void resolve() {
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

  /// Several targets must be compatible: no two in exclusive regions of one compound state.
  void check_consistent(const Transition& t) {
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

  // ---- expression compilation (native and null datamodels) ----

  enum class Kind { Value, Cond, Location, Script };

  void compile(Expr& e, Kind k, native::Compiler& c) {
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

  void compile_block(Block& b, native::Compiler& c) {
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

  void compile_params(std::vector<Param>& ps, native::Compiler& c) {
    for (auto& p : ps) {
      compile(p.expr, Kind::Value, c);
      compile(p.location, Kind::Location, c);
    }
  }

  void compile_all() {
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

  std::string file_;
  Positions pos_;
  std::string base_dir_;
  const LoadOptions& opts_;
  std::unique_ptr<Model> m_;
  std::set<std::string> ids_, data_ids_;
  std::unordered_map<std::string, int> state_index_;
  size_t state_index_size_ = 0;
  std::vector<PendingTargets> pending_targets_;
  int depth_ = 0;
};

std::shared_ptr<const Chart> load(std::string_view xml, std::string source_name, std::string base_dir,
                                  const LoadOptions& opts) {
  pugi::xml_document doc;
  pugi::xml_parse_result r =
      doc.load_buffer(xml.data(), xml.size(), pugi::parse_default | pugi::parse_ws_pcdata_single, pugi::encoding_utf8);
  Positions pos(xml);
  if (!r) {
    auto [l, c] = pos.at(r.offset);
    throw LoadError(source_name, l, c, std::string("XML: ") + r.description());
  }
  Builder b(source_name, xml, std::move(base_dir), opts);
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
