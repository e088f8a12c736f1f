// Session, part 3 of 3: executable content and event I/O — raising error events, running <onentry>/
// <onexit>/<transition> blocks (<raise>, <log>, <assign>, <if>, <foreach>, <script>, <cancel>),
// <content>/<param>/namelist values and done data, <send> (delays in CSS2 time, targets in this
// tree or over the BasicHTTP Event I/O Processor as a form body) and <invoke>/<finalize> of child
// sessions. See session.cpp for the queues the events go to.
#include "session.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>

#include "kestrel/hcsm/bindings.hpp"
#include "session_internal.hpp"

namespace kestrel::hcsm::detail {
namespace {

/// CSS2 time: "1.5s", "200ms", also "2min", "1h"; a bare number is milliseconds.
std::optional<Time> parse_delay(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  if (s.empty()) return Time{0};
  double v = 0;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc() || v < 0 || !std::isfinite(v)) return std::nullopt;
  std::string_view unit(r.ptr, static_cast<size_t>(s.data() + s.size() - r.ptr));
  double us;
  if (unit == "ms" || unit.empty()) us = v * 1e3;
  else if (unit == "s") us = v * 1e6;
  else if (unit == "min") us = v * 60e6;
  else if (unit == "h") us = v * 3600e6;
  else return std::nullopt;
  return Time{static_cast<int64_t>(std::llround(us))};
}

/// A form value: strings as they are, other scalars as displayed, structures as JSON.
std::string form_value(const Value& v) {
  if (v.is_null()) return {};
  if (const std::string* x = xml_text(v)) return *x;
  if (v.is_string()) return v.as_string();
  if (v.is_list() || v.is_map()) return v.to_json();
  return v.to_display();
}

std::string http_form_body(const std::string& event, const Value& data, bool content) {
  std::string body;
  auto add = [&](std::string_view k, const std::string& v) {
    if (!body.empty()) body += '&';
    body += form_encode(k);
    body += '=';
    body += form_encode(v);
  };
  if (!event.empty()) add("_scxmleventname", event);
  if (content) {
    if (!data.is_null()) add("content", form_value(data));
  } else if (data.is_map()) {
    for (const auto& [k, v] : data.as_map()) add(k, form_value(v));
  }
  return body;
}

}  // namespace

// ---------------------------------------------------------------- executable content

void Session::raise_error(const char* name, const std::string& msg, const std::string& sendid, const char* tag,
                          int line, int col) {
  EventRec e;
  e.name = name;
  e.type = EventType::Platform;
  e.sendid = sendid;
  // Error data names the element and where it is, as SCION does: {tagname, line, column, reason}.
  ValueMap data;
  if (tag) data.emplace_back("tagname", Value(tag));
  if (line > 0) {
    data.emplace_back("line", Value(line));
    data.emplace_back("column", Value(col));
  }
  data.emplace_back("reason", Value(msg));
  e.data = Value(std::move(data));
  internal_.push(std::move(e));
  if (tracing_) rec_.errors.push_back(std::string(name) + ": " + msg);
}

bool Session::exec_block(const Block& b) {
  for (const Action& a : b) {
    try {
      exec_action(a);
    } catch (const ExecError& e) {
      int line = e.tag ? e.line : a.line, col = e.tag ? e.col : a.col;
      raise_error(e.event, std::string(e.what()) + " (" + m_.source_name + ":" + std::to_string(line) + ")",
                  e.sendid, e.tag, line, col);
      return false;
    }
  }
  return true;
}

Value Session::content_value(const Content& c) {
  if (c.expr) return dm_->evaluate(c.expr);
  return dm_->content_value(c.text);
}

Value Session::eval_params(const std::vector<Expr>& namelist, const std::vector<Param>& params, bool* any) {
  ValueMap out;
  for (const Expr& n : namelist) {
    if (!dm_->is_location(n)) throw ExecError("namelist: '" + n.text + "' is not a location");
    out.emplace_back(n.text, dm_->evaluate(n));
  }
  for (const Param& p : params) {
    if (p.location && !dm_->is_location(p.location))
      throw ExecError("<param name=\"" + p.name + "\">: '" + p.location.text + "' is not a location");
    out.emplace_back(p.name, dm_->evaluate(p.expr ? p.expr : p.location));
  }
  *any = !out.empty();
  return out.empty() ? Value() : Value(std::move(out));
}

Value Session::done_data(int s) {
  const DoneData& dd = st(s).donedata;
  if (!dd.present) return Value();
  try {
    if (dd.content.present) return content_value(dd.content);
    bool any = false;
    return eval_params({}, dd.params, &any);
  } catch (const ExecError& e) {
    raise_error("error.execution", std::string("<donedata>: ") + e.what());
    return Value();
  }
}

namespace {
const char* tag_of(ActionKind k) {
  switch (k) {
    case ActionKind::Raise: return "raise";
    case ActionKind::Send: return "send";
    case ActionKind::Cancel: return "cancel";
    case ActionKind::Log: return "log";
    case ActionKind::Assign: return "assign";
    case ActionKind::If: return "if";
    case ActionKind::Foreach: return "foreach";
    case ActionKind::Script: return "script";
  }
  return "?";
}
}  // namespace

void Session::exec_action(const Action& a) {
  try {
    exec_action_inner(a);
  } catch (ExecError& e) {
    if (!e.tag) {
      e.tag = tag_of(a.kind);
      e.line = a.line;
      e.col = a.col;
    }
    throw;
  }
}

void Session::exec_action_inner(const Action& a) {
  switch (a.kind) {
    case ActionKind::Raise: {
      EventRec e;
      e.name = a.name;
      e.type = EventType::Internal;
      internal_.push(std::move(e));
      return;
    }
    case ActionKind::Log: {
      Value v = a.expr ? dm_->evaluate(a.expr) : Value();
      std::string line = a.name.empty() ? v.to_display() : a.name + (a.expr ? ": " + v.to_display() : "");
      if (tracing_) rec_.logs.push_back(line);
      if (tree_->log) *tree_->log << line << '\n';
      return;
    }
    case ActionKind::Assign:
      if (a.expr) dm_->assign(a.location, a.expr);
      else dm_->assign_value(a.location, dm_->content_value(a.content.text));
      return;
    case ActionKind::Script: dm_->script(a.expr); return;
    case ActionKind::If:
      for (size_t i = 0; i < a.conds.size(); ++i) {
        if (!a.conds[i] || dm_->condition(a.conds[i])) {
          for (const Action& x : a.branches[i]) exec_action(x);
          return;
        }
      }
      return;
    case ActionKind::Foreach: exec_foreach(a); return;
    case ActionKind::Cancel: {
      std::string id = a.expr ? dm_->evaluate(a.expr).to_display() : a.name;
      tree_->erase_timers_if([&](const Timer& t) { return t.owner == this && t.sendid == id; });
      return;
    }
    case ActionKind::Send: exec_send(a); return;
  }
}

void Session::exec_foreach(const Action& a) {
  std::vector<Value> items = dm_->iterate(a.expr);
  dm_->ensure_variable(a.location);
  if (a.index) dm_->ensure_variable(a.index);
  if (!dm_->is_location(a.location)) throw ExecError("<foreach> item '" + a.location.text + "' is not a variable");
  if (a.index && !dm_->is_location(a.index)) throw ExecError("<foreach> index '" + a.index.text + "' is not a variable");
  for (size_t i = 0; i < items.size(); ++i) {
    dm_->assign_value(a.location, items[i]);
    if (a.index) dm_->assign_value(a.index, Value(static_cast<int64_t>(i)));
    for (const Action& x : a.branches[0]) exec_action(x);
  }
}

void Session::exec_send(const Action& a) {
  const SendSpec& s = *a.send;
  std::string sendid = s.id;
  if (s.idlocation) {
    sendid = sessionid_ + ".send." + std::to_string(++send_counter_);
    dm_->assign_value(s.idlocation, Value(sendid));
  }
  EventRec e;
  e.name = s.eventexpr ? dm_->evaluate(s.eventexpr).to_display() : s.event;
  std::string target = s.targetexpr ? dm_->evaluate(s.targetexpr).to_display() : s.target;
  std::string type = s.typeexpr ? dm_->evaluate(s.typeexpr).to_display() : s.type;
  Time delay{0};
  if (s.delayexpr || !s.delay.empty()) {
    std::string d;
    if (s.delayexpr) {
      Value dv = dm_->evaluate(s.delayexpr);
      d = dv.is_number() ? std::to_string(dv.as_double()) + "ms" : dv.to_display();
    } else {
      d = s.delay;
    }
    auto pd = parse_delay(d);
    if (!pd) throw ExecError("bad delay '" + d + "' (expected e.g. 500ms, 1.5s)");
    delay = *pd;
  }
  if (s.content.present) {
    e.data = content_value(s.content);
  } else {
    bool any = false;
    e.data = eval_params(s.namelist, s.params, &any);
  }
  TargetKind kind = TargetKind::Self;
  std::string name;
  if (is_basic_http_type(type) && tree_->http) {
    // C.2.2: POST parameters _scxmleventname, the namelist and <param>s, or "content" for <content>.
    if (target.empty()) {
      raise_error("error.communication", "BasicHTTP <send> without a target", sendid, "send", a.line, a.col);
      return;
    }
    kind = TargetKind::Http;
    name = target;
    e.data = Value(http_form_body(e.name, e.data, s.content.present));
  } else if (!is_scxml_type(type)) {
    throw ExecError("unsupported send type '" + type + "'" +
                        (is_basic_http_type(type) ? " (no BasicHTTP processor configured)" : ""),
                    "error.execution", sendid);
  } else if (target.empty()) kind = TargetKind::Self;
  else if (target == "#_internal") kind = TargetKind::Internal;
  else if (target == "#_parent") kind = TargetKind::Parent;
  else if (target.rfind("#_scxml_", 0) == 0) {
    kind = TargetKind::SessionId;
    name = target.substr(8);
  } else if (target.rfind("#_", 0) == 0) {
    kind = TargetKind::Child;
    name = target.substr(2);
  } else {
    throw ExecError("unsupported send target '" + target + "'", "error.execution", sendid);
  }
  e.type = EventType::External;
  e.sendid = sendid;
  e.origin = "#_scxml_";
  e.origin += sessionid_;
  e.origintype = kScxmlType;
  if (tracing_) rec_.sends.push_back(e.name + (target.empty() ? "" : "->" + target));
  if (delay.count() > 0) {
    if (tree_->timers.size() >= tree_->max_pending)
      throw ExecError("too many delayed sends pending (" + std::to_string(tree_->max_pending) + ")", "error.execution", sendid);
    Timer t;
    t.due = tree_->now + delay;
    t.seq = ++tree_->seq;
    t.owner = this;
    t.sendid = sendid;
    t.target = kind;
    t.target_name = std::move(name);
    t.event = std::move(e);
    tree_->push_timer(std::move(t));
    return;
  }
  deliver_error_.clear();
  if (!deliver(kind, name, std::move(e), StepCause::Send)) {
    std::string why = "cannot reach send target '" + target + "'";
    if (!deliver_error_.empty()) why += ": " + deliver_error_;
    raise_error("error.communication", why, sendid);
  }
}

// ---------------------------------------------------------------- invoke

Session::Child* Session::find_child(std::string_view invokeid) {
  for (Child& c : children_)
    if (c.invokeid == invokeid) return &c;
  return nullptr;
}

void Session::start_invokes() {
  if (states_to_invoke_.empty()) return;
  std::vector<int> todo;
  todo.swap(states_to_invoke_);
  std::sort(todo.begin(), todo.end());
  for (int s : todo)
    for (const Invoke& inv : st(s).invokes) {
      if (!active_[static_cast<size_t>(s)]) break;
      start_invoke(inv);
    }
}

void Session::start_invoke(const Invoke& inv) {
  std::string id = inv.id;
  try {
    if (id.empty()) {
      id = st(inv.state).id + "." + sessionid_ + "." + std::to_string(++invoke_counter_);
      if (inv.idlocation) dm_->assign_value(inv.idlocation, Value(id));
    }
    std::string type = inv.typeexpr ? dm_->evaluate(inv.typeexpr).to_display() : inv.type;
    if (!type.empty() && !is_scxml_type(type)) throw ExecError("unsupported invoke type '" + type + "'");
    int depth = 1;
    for (const Session* p = parent_; p; p = p->parent_) ++depth;
    if (depth > tree_->max_invoke_depth)
      throw ExecError("<invoke> nested " + std::to_string(depth) + " deep, over the limit of " +
                      std::to_string(tree_->max_invoke_depth) + " (does a chart invoke itself?)");
    std::shared_ptr<const Chart> chart = inv.inline_chart;
    LoadOptions lo;
    lo.bindings = m_.bindings;
    lo.allowed_roots = m_.access.roots;
    lo.max_file_bytes = m_.access.max_bytes;
    if (!chart) {
      if (inv.content.present) {
        Value v = content_value(inv.content);
        std::string text = xml_text(v) ? *xml_text(v) : v.to_display();
        chart = load_chart_text(text, m_.source_name + "#" + id, lo);
      } else {
        std::string src = inv.srcexpr ? dm_->evaluate(inv.srcexpr).to_display() : inv.src;
        if (src.empty()) throw ExecError("<invoke> needs src, srcexpr or <content>");
        if (inv.srcexpr) src = resolve_ref(src, m_.base_dir).string();
        try {
          check_inside(m_.access, src);
        } catch (const std::runtime_error& e) {
          throw ExecError(e.what());
        }
        chart = load_chart(src, lo);
      }
    }
    bool any = false;
    Value params = eval_params(inv.namelist, inv.params, &any);
    std::vector<std::pair<std::string, Value>> overrides;
    if (any)
      for (const auto& [k, v] : params.as_map()) overrides.emplace_back(k, v);
    Child c;
    c.invokeid = id;
    c.state = inv.state;
    c.invoke_index = inv.index_in_state;
    c.autoforward = inv.autoforward;
    c.inv = &inv;
    std::string child_sid = sessionid_ + "." + std::to_string(++invoke_counter_);
    std::string tname = trace_name_.empty() ? id : trace_name_ + "/" + id;
    c.session = std::make_unique<Session>(chart, tree_, this, child_sid, id, tname);
    Session* child = c.session.get();
    children_.push_back(std::move(c));
    child->start(&overrides);
  } catch (const LoadError& e) {
    raise_error("error.execution", std::string("<invoke>: ") + e.what());
  } catch (const ExecError& e) {
    raise_error("error.execution", std::string("<invoke>: ") + e.what());
  }
}

void Session::cancel_invokes(int state) {
  for (Child& c : children_) {
    if (c.state != state || !c.session) continue;
    if (c.session->running()) cancelled_invokes_.push_back(c.invokeid);  // finished: its done.invoke stands
    c.session.reset();
  }
}

}  // namespace kestrel::hcsm::detail
