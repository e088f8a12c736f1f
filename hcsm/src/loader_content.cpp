// SCXML loader, executable content and data: <raise>, <log>, <assign>, <if>/<elseif>/<else>,
// <foreach>, <script>, <send>, <cancel> blocks; <data> declarations; <invoke> with <param>, <content>
// and <finalize>; and file resolution — a src attribute names a file that must lie inside the folders
// the chart may read (LoadOptions::allowed_roots) and within the size bound. Part of the Builder
// declared in loader_builder.hpp; the document walk that calls these is in loader.cpp.
#include <algorithm>
#include <fstream>
#include <sstream>

#include "file_access.hpp"
#include "kestrel/hcsm/bindings.hpp"
#include "loader_builder.hpp"

namespace kestrel::hcsm::detail::loader {

DataDecl Builder::build_data(pugi::xml_node d) {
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

bool Builder::has_content(pugi::xml_node n) {
  for (pugi::xml_node c : n.children()) {
    if (c.type() == pugi::node_element) return true;
    if ((c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) && !trim(c.value()).empty()) return true;
  }
  return false;
}

std::string Builder::inner_text(pugi::xml_node n) {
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

std::string Builder::resolve_src(pugi::xml_node n, std::string s) {
  std::filesystem::path p = resolve_ref(std::move(s), base_dir_);
  try {
    check_inside(m_->access, p);
  } catch (const std::runtime_error& e) {
    fail(n, e.what());
  }
  return p.string();
}

Content Builder::build_content(pugi::xml_node c) {
  check_attrs(c, {"expr"});
  Content ct;
  ct.present = true;
  ct.expr = expr_attr(c, "expr");
  if (ct.expr && has_content(c)) fail(c, "<content> has either expr or children");
  for (pugi::xml_node x : c.children()) ct.is_xml = ct.is_xml || x.type() == pugi::node_element;
  ct.text = inner_text(c);
  return ct;
}

Param Builder::build_param(pugi::xml_node p) {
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

std::vector<Expr> Builder::namelist(pugi::xml_node n) {
  std::vector<Expr> out;
  Expr base = expr_attr(n, "namelist");
  for (auto& id : split_ws(base.text)) {
    Expr e = base;
    e.text = id;
    out.push_back(e);
  }
  return out;
}

Invoke Builder::build_invoke(pugi::xml_node n) {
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

Block Builder::build_block(pugi::xml_node n) {
  Block b;
  for (pugi::xml_node c : n.children()) {
    if (c.type() == pugi::node_pcdata && !trim(c.value()).empty())
      fail(n, "unexpected text inside <" + local_name(n.name()) + ">");
    if (c.type() != pugi::node_element || !is_scxml_element(c)) continue;
    b.push_back(build_action(c));
  }
  return b;
}

Action Builder::build_action(pugi::xml_node c) {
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

}  // namespace kestrel::hcsm::detail::loader
