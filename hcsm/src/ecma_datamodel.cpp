// The ECMAScript datamodel on Duktape 2.7: one heap per session, <data> as global variables,
// _event/_sessionid/_name/_ioprocessors as read-only globals, In() as a native function.
// Expressions are compiled on first use and cached per Expr in the heap stash.
#include <duktape.h>

#include <pugixml.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <unordered_map>

#include "datamodel.hpp"
#include "ecma_budget.hpp"
#include "http_link.hpp"

namespace kestrel::hcsm::detail {
namespace {

constexpr const char* kScxmlType = "http://www.w3.org/TR/scxml/#SCXMLEventProcessor";

/// XML content becomes a small read-only DOM (document, elements, text): enough for
/// getElementsByTagName / getAttribute / childNodes / textContent, as the W3C tests use it.
constexpr const char* kDomPrelude = R"js(
var __kestrel_dom = (function() {
  function find(node, name, out) {
    for (var i = 0; i < node.childNodes.length; i++) {
      var c = node.childNodes[i];
      if (c.nodeType === 1) { if (name === '*' || c.tagName === name) out.push(c); find(c, name, out); }
    }
    return out;
  }
  function text(node) {
    if (node.nodeType === 3) return node.nodeValue;
    var s = ''; for (var i = 0; i < node.childNodes.length; i++) s += text(node.childNodes[i]); return s;
  }
  function build(x) {
    if (typeof x === 'string') return { nodeType: 3, nodeName: '#text', nodeValue: x, textContent: x, childNodes: [] };
    var el = { nodeType: 1, tagName: x.tag, nodeName: x.tag, localName: x.tag, attributes: x.attrs, childNodes: [] };
    for (var i = 0; i < x.children.length; i++) el.childNodes.push(build(x.children[i]));
    el.getAttribute = function(n) { return Object.prototype.hasOwnProperty.call(this.attributes, n) ? this.attributes[n] : null; };
    el.hasAttribute = function(n) { return Object.prototype.hasOwnProperty.call(this.attributes, n); };
    el.getElementsByTagName = function(n) { return find(this, n, []); };
    el.textContent = text(el);
    el.firstChild = el.childNodes.length ? el.childNodes[0] : null;
    return el;
  }
  return function(roots) {
    var doc = { nodeType: 9, nodeName: '#document', childNodes: [] };
    for (var i = 0; i < roots.length; i++) doc.childNodes.push(build(roots[i]));
    doc.documentElement = null;
    for (var j = 0; j < doc.childNodes.length; j++) if (doc.childNodes[j].nodeType === 1) { doc.documentElement = doc.childNodes[j]; break; }
    doc.getElementsByTagName = function(n) { return find(this, n, []); };
    doc.textContent = text(doc);
    return doc;
  };
})();
)js";

constexpr const char* kXmlKey = kXmlValueKey;

/// eval and Function compile source at run time: route it through the budget rewriter too (eval
/// becomes an indirect, global-scope eval). A defence against scripts that do not end by accident,
/// not a sandbox: code can still shadow the tick function on purpose.
constexpr const char* kBudgetPrelude = R"js(
(function (g) {
  var E = g.eval, F = g.Function, I = g.__kestrel_instrument__;
  var ev = function (s) { return E(typeof s === 'string' ? I(s) : s); };
  var fn = function () {
    var a = Array.prototype.slice.call(arguments);
    if (a.length) a[a.length - 1] = I(String(a[a.length - 1]));
    return F.apply(this, a);
  };
  fn.prototype = F.prototype;
  Object.defineProperty(F.prototype, 'constructor', { value: fn, writable: false, configurable: false });
  Object.defineProperty(g, 'eval', { value: ev, writable: false, configurable: false });
  Object.defineProperty(g, 'Function', { value: fn, writable: false, configurable: false });
})(this);
)js";

class EcmaDataModel;

duk_ret_t js_in(duk_context* ctx);
duk_ret_t js_tick(duk_context* ctx);
duk_ret_t js_instrument(duk_context* ctx);

class EcmaDataModel final : public DataModel {
 public:
  explicit EcmaDataModel(const SessionView& v) : view_(v) {}
  ~EcmaDataModel() override {
    if (ctx_) duk_destroy_heap(ctx_);
  }

  /// The heap is created on first use, so charts that never evaluate anything cost no heap.
  void ensure() {
    if (!ctx_) create_heap();
    meter_.ticks_left = view_.script_budget;  // each evaluation gets the whole budget
    meter_.spent = false;
    meter_.heap_full = false;
    if (event_dirty_) {
      event_dirty_ = false;
      push_event(event_);
    }
  }

  void create_heap() {
    meter_.heap_limit = view_.script_memory_bytes;
    ctx_ = duk_create_heap(ScriptMeter::alloc, ScriptMeter::realloc, ScriptMeter::free, &meter_, nullptr);
    if (!ctx_) throw ExecError("cannot create the ECMAScript heap");
    duk_push_global_object(ctx_);
    duk_push_string(ctx_, kTickFunction);
    duk_push_c_function(ctx_, js_tick, 0);
    duk_def_prop(ctx_, -3, DUK_DEFPROP_HAVE_VALUE | DUK_DEFPROP_CLEAR_WRITABLE | DUK_DEFPROP_CLEAR_CONFIGURABLE);
    duk_push_string(ctx_, "__kestrel_instrument__");
    duk_push_c_function(ctx_, js_instrument, 1);
    duk_def_prop(ctx_, -3, DUK_DEFPROP_HAVE_VALUE | DUK_DEFPROP_CLEAR_WRITABLE | DUK_DEFPROP_CLEAR_CONFIGURABLE);
    duk_pop(ctx_);
    if (duk_peval_string_noresult(ctx_, kBudgetPrelude) != 0) throw ExecError("budget prelude failed");
    duk_push_heap_stash(ctx_);
    duk_push_pointer(ctx_, this);
    duk_put_prop_string(ctx_, -2, "dm");
    duk_push_array(ctx_);
    duk_put_prop_string(ctx_, -2, "code");
    duk_pop(ctx_);
    if (duk_peval_string_noresult(ctx_, kDomPrelude) != 0) throw ExecError("DOM prelude failed");
    duk_push_global_object(ctx_);
    duk_push_c_function(ctx_, js_in, 1);
    duk_put_prop_string(ctx_, -2, "In");
    duk_pop(ctx_);
    define_readonly("_sessionid", [&] { duk_push_string(ctx_, view_.sessionid.c_str()); });
    define_readonly("_name", [&] { duk_push_string(ctx_, view_.name.c_str()); });
    define_readonly("_ioprocessors", [&] {
      duk_push_object(ctx_);
      for (const char* key : {kScxmlType, "scxml"}) {
        duk_push_object(ctx_);
        duk_push_string(ctx_, ("#_scxml_" + view_.sessionid).c_str());
        duk_put_prop_string(ctx_, -2, "location");
        duk_put_prop_string(ctx_, -2, key);
      }
      if (!view_.http_location.empty()) {
        for (const char* key : {kBasicHttpType, "basichttp"}) {
          duk_push_object(ctx_);
          duk_push_string(ctx_, view_.http_location.c_str());
          duk_put_prop_string(ctx_, -2, "location");
          duk_put_prop_string(ctx_, -2, key);
        }
      }
    });
  }

  bool in_state(std::string_view id) const {
    const Model& m = *view_.model;
    for (size_t i = 1; i < m.states.size(); ++i)
      if (m.states[i].id == id) return view_.active[i] != 0;
    return false;
  }

  void declare(const DataDecl& d) override {
    ensure();
    duk_push_global_object(ctx_);
    if (!duk_has_prop_string(ctx_, -1, d.id.c_str())) {
      duk_push_undefined(ctx_);
      duk_put_prop_string(ctx_, -2, d.id.c_str());
    }
    duk_pop(ctx_);
  }

  void initialize(const DataDecl& d, const Value* override) override {
    ensure();
    if (override) {
      push_value(*override);
    } else if (d.expr) {
      eval_push(d.expr);
    } else if (d.has_inline) {
      push_content(d.inline_text);
    } else if (!d.src.empty()) {
      push_content(read_data_src(*view_.model, d));
    } else {
      return;
    }
    duk_push_global_object(ctx_);
    duk_swap_top(ctx_, -2);
    duk_put_prop_string(ctx_, -2, d.id.c_str());
    duk_pop(ctx_);
  }

  void set_event(const EventRec* e) override {
    event_ = e;
    event_dirty_ = true;
  }

  void push_event(const EventRec* e) {
    duk_push_global_object(ctx_);
    duk_push_string(ctx_, "_event");
    if (!e) {
      duk_push_undefined(ctx_);
    } else {
      duk_push_object(ctx_);
      put_str("name", e->name);
      put_str("type", to_string(e->type));
      put_opt("sendid", e->sendid);
      put_opt("origin", e->origin);
      put_opt("origintype", e->origintype);
      put_opt("invokeid", e->invokeid);
      if (!e->raw.empty()) put_str("raw", e->raw);
      if (e->data.is_null()) duk_push_undefined(ctx_);
      else push_value(e->data);
      duk_put_prop_string(ctx_, -2, "data");
      duk_freeze(ctx_, -1);
    }
    duk_def_prop(ctx_, -3, DUK_DEFPROP_HAVE_VALUE | DUK_DEFPROP_CLEAR_WRITABLE | DUK_DEFPROP_SET_CONFIGURABLE |
                              DUK_DEFPROP_FORCE);
    duk_pop(ctx_);
  }

  Value evaluate(const Expr& e) override {
    ensure();
    eval_push(e);
    Value v = to_value(-1, 0);
    duk_pop(ctx_);
    return v;
  }

  bool condition(const Expr& e) override {
    ensure();
    eval_push(e);
    bool b = duk_to_boolean(ctx_, -1) != 0;
    duk_pop(ctx_);
    return b;
  }

  void assign(const Expr& location, const Expr& expr) override {
    ensure();
    check_location(location);
    eval_push(expr);
    store_top(location);
  }

  void assign_value(const Expr& location, const Value& v) override {
    ensure();
    check_location(location);
    push_value(v);
    store_top(location);
  }

  void script(const Expr& body) override {
    ensure();
    push_compiled(body, Code::Program);
    if (armed_pcall(0) != 0) throw_top("script");
    duk_pop(ctx_);
  }

  std::vector<Value> iterate(const Expr& array) override {
    ensure();
    eval_push(array);
    if (!duk_is_array(ctx_, -1)) {
      duk_pop(ctx_);
      throw ExecError("<foreach> array '" + array.text + "' is not an array");
    }
    std::vector<Value> out;
    duk_size_t n = duk_get_length(ctx_, -1);
    for (duk_size_t i = 0; i < n; ++i) {
      duk_get_prop_index(ctx_, -1, static_cast<duk_uarridx_t>(i));
      out.push_back(to_value(-1, 0));
      duk_pop(ctx_);
    }
    duk_pop(ctx_);
    return out;
  }

  Value content_value(const std::string& text) override {
    ensure();
    if (looks_like_xml(text)) return Value(ValueMap{{kXmlKey, Value(text)}});
    push_content(text);
    Value v = to_value(-1, 0);
    duk_pop(ctx_);
    return v;
  }

  bool is_location(const Expr& location) override {
    ensure();
    try {
      push_compiled(location, Code::Setter);
      duk_pop(ctx_);
      return true;
    } catch (const ExecError&) {
      return false;
    }
  }

  void ensure_variable(const Expr& location) override {
    ensure();
    std::string t = location.text;
    size_t b = t.find_first_not_of(" \t\r\n"), e = t.find_last_not_of(" \t\r\n");
    if (b == std::string::npos) return;
    t = t.substr(b, e - b + 1);
    for (char c : t)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '$') return;
    if (std::isdigit(static_cast<unsigned char>(t[0]))) return;
    duk_push_global_object(ctx_);
    if (!duk_has_prop_string(ctx_, -1, t.c_str())) {
      duk_push_undefined(ctx_);
      duk_put_prop_string(ctx_, -2, t.c_str());
    }
    duk_pop(ctx_);
  }

  std::optional<Value> variable(std::string_view name) const override {
    if (!ctx_) return std::nullopt;
    duk_push_global_object(ctx_);
    std::string n(name);
    if (!duk_has_prop_string(ctx_, -1, n.c_str())) {
      duk_pop(ctx_);
      return std::nullopt;
    }
    duk_get_prop_string(ctx_, -1, n.c_str());
    Value v = const_cast<EcmaDataModel*>(this)->to_value(-1, 0);
    duk_pop_2(ctx_);
    return v;
  }

 private:
  enum class Code { Expression, Program, Setter };

  template <class F>
  void define_readonly(const char* name, F push) {
    duk_push_global_object(ctx_);
    duk_push_string(ctx_, name);
    push();
    duk_def_prop(ctx_, -3, DUK_DEFPROP_HAVE_VALUE | DUK_DEFPROP_CLEAR_WRITABLE);
    duk_pop(ctx_);
  }

  void put_str(const char* key, const std::string& v) {
    duk_push_lstring(ctx_, v.data(), v.size());
    duk_put_prop_string(ctx_, -2, key);
  }
  void put_opt(const char* key, std::string_view v) {
    if (v.empty()) duk_push_undefined(ctx_);
    else duk_push_lstring(ctx_, v.data(), v.size());
    duk_put_prop_string(ctx_, -2, key);
  }

  [[noreturn]] void throw_top(const std::string& what) {
    std::string msg = duk_safe_to_string(ctx_, -1);
    // Once a limit is hit, Duktape's own error could not be built (its allocation fails too): it
    // says "DoubleError: error in error handling", which is noise beside the limit.
    const std::string duk = msg.rfind("DoubleError", 0) == 0 ? "" : " (" + msg + ")";
    if (meter_.heap_full)
      msg = "ECMAScript heap limit of " + std::to_string(view_.script_memory_bytes) +
            " bytes reached: a string or array that grows without bound?" + duk;
    else if (meter_.spent)
      msg = "execution budget of " + std::to_string(view_.script_budget) +
            " operations (loop iterations, calls, allocations, regular-expression steps) spent: a loop, "
            "recursion or backtracking regular expression that does not end?" + duk;
    duk_pop(ctx_);
    throw ExecError(what + ": " + msg);
  }

  /// duk_pcall with the meter armed: allocations inside count and may fail.
  duk_int_t armed_pcall(duk_idx_t nargs) {
    ScriptMeter::Armed a(meter_);
    return duk_pcall(ctx_, nargs);
  }

  /// Pushes the compiled function for `e` (compiling and caching it on first use).
  void push_compiled(const Expr& e, Code kind) {
    auto key = std::make_pair(&e, kind);
    auto it = cache_.find(key);
    duk_push_heap_stash(ctx_);
    duk_get_prop_string(ctx_, -1, "code");
    if (it != cache_.end()) {
      duk_get_prop_index(ctx_, -1, it->second);
      duk_remove(ctx_, -2);
      duk_remove(ctx_, -2);
      return;
    }
    std::string src;
    duk_uint_t flags = 0;

    switch (kind) {
      case Code::Expression: {
        std::string body = e.text;  // "new testobject();" is an expression statement: drop the ';'
        while (!body.empty() && (std::isspace(static_cast<unsigned char>(body.back())) || body.back() == ';'))
          body.pop_back();
        src = "(" + body + "\n)";
        flags = DUK_COMPILE_EVAL;
        break;
      }
      case Code::Program: src = e.text; break;
      case Code::Setter:
        src = "(function(__v){" + e.text + "\n=__v;})";
        flags = DUK_COMPILE_EVAL;
        break;
    }
    src = instrument_ecmascript(src);
    duk_push_string(ctx_, view_.model->source_name.c_str());
    if (ScriptMeter::Armed a(meter_); duk_pcompile_lstring_filename(ctx_, flags, src.data(), src.size()) != 0) {
      std::string msg = duk_safe_to_string(ctx_, -1);
      duk_pop_3(ctx_);
      throw ExecError("cannot compile '" + e.text + "': " + msg);
    }
    if (kind == Code::Setter) {  // evaluate the eval code once to get the function object
      if (armed_pcall(0) != 0) {
        std::string msg = duk_safe_to_string(ctx_, -1);
        duk_pop_3(ctx_);
        throw ExecError("bad location '" + e.text + "': " + msg);
      }
    }
    auto idx = static_cast<duk_uarridx_t>(next_code_++);
    duk_dup_top(ctx_);
    duk_put_prop_index(ctx_, -3, idx);
    duk_remove(ctx_, -2);
    duk_remove(ctx_, -2);
    cache_.emplace(key, idx);
  }

  void eval_push(const Expr& e) {
    if (!e.present) {
      duk_push_undefined(ctx_);
      return;
    }
    push_compiled(e, Code::Expression);
    if (armed_pcall(0) != 0) throw_top("'" + e.text + "'");
  }

  void check_location(const Expr& location) {
    // A location must name something that exists: its first identifier must be a declared variable.
    std::string_view t = location.text;
    size_t b = t.find_first_not_of(" \t\r\n");
    if (b == std::string_view::npos) throw ExecError("empty location");
    size_t e = b;
    while (e < t.size() && (std::isalnum(static_cast<unsigned char>(t[e])) || t[e] == '_' || t[e] == '$')) ++e;
    std::string root(t.substr(b, e - b));
    if (root.empty()) throw ExecError("bad location '" + location.text + "'");
    if (root == "_sessionid" || root == "_event" || root == "_ioprocessors" || root == "_name")
      throw ExecError("'" + root + "' is a read-only system variable");
    duk_push_global_object(ctx_);
    bool has = duk_has_prop_string(ctx_, -1, root.c_str()) != 0;
    duk_pop(ctx_);
    if (!has) throw ExecError("location '" + location.text + "' is not declared");
  }

  void store_top(const Expr& location) {
    push_compiled(location, Code::Setter);
    duk_swap_top(ctx_, -2);
    if (armed_pcall(1) != 0) throw_top("assign to '" + location.text + "'");
    duk_pop(ctx_);
  }

  static bool looks_like_xml(const std::string& text) {
    size_t b = text.find_first_not_of(" \t\r\n");
    return b != std::string::npos && text[b] == '<';
  }

  void push_xml_node(const pugi::xml_node& n) {
    if (n.type() == pugi::node_pcdata || n.type() == pugi::node_cdata) {
      duk_push_string(ctx_, n.value());
      return;
    }
    duk_push_object(ctx_);
    duk_push_string(ctx_, n.name());
    duk_put_prop_string(ctx_, -2, "tag");
    duk_push_object(ctx_);
    for (auto a : n.attributes()) {
      duk_push_string(ctx_, a.value());
      duk_put_prop_string(ctx_, -2, a.name());
    }
    duk_put_prop_string(ctx_, -2, "attrs");
    duk_push_array(ctx_);
    duk_uarridx_t i = 0;
    for (auto c : n.children()) {
      if (c.type() != pugi::node_element && c.type() != pugi::node_pcdata && c.type() != pugi::node_cdata) continue;
      push_xml_node(c);
      duk_put_prop_index(ctx_, -2, i++);
    }
    duk_put_prop_string(ctx_, -2, "children");
  }

  /// Pushes a DOM document for XML text; false (nothing pushed) when it does not parse.
  bool push_dom(const std::string& text) {
    pugi::xml_document doc;
    if (!doc.load_buffer(text.data(), text.size(), pugi::parse_default)) return false;
    duk_get_global_string(ctx_, "__kestrel_dom");
    duk_push_array(ctx_);
    duk_uarridx_t i = 0;
    for (auto c : doc.children()) {
      if (c.type() != pugi::node_element) continue;
      push_xml_node(c);
      duk_put_prop_index(ctx_, -2, i++);
    }
    if (duk_pcall(ctx_, 1) != 0) {
      duk_pop(ctx_);
      return false;
    }
    duk_push_string(ctx_, kXmlKey);  // the source, not enumerable: lets the DOM travel as XML
    duk_push_lstring(ctx_, text.data(), text.size());
    duk_def_prop(ctx_, -3, DUK_DEFPROP_HAVE_VALUE | DUK_DEFPROP_HAVE_ENUMERABLE | DUK_DEFPROP_HAVE_WRITABLE);
    return true;
  }

  void push_content(const std::string& text) {
    if (looks_like_xml(text) && push_dom(text)) return;
    // JSON when it parses; otherwise the text with leading/trailing whitespace removed and inner
    // whitespace runs collapsed (the way the W3C tests expect space-normalised strings).
    duk_push_lstring(ctx_, text.data(), text.size());
    if (duk_safe_call(ctx_, [](duk_context* c, void*) -> duk_ret_t {
          duk_json_decode(c, -1);
          return 1;
        }, nullptr, 1, 1) == 0)
      return;
    duk_pop(ctx_);
    std::string norm;
    bool space = false;
    for (char c : text) {
      if (std::isspace(static_cast<unsigned char>(c))) {
        space = !norm.empty();
      } else {
        if (space) norm += ' ';
        space = false;
        norm += c;
      }
    }
    duk_push_lstring(ctx_, norm.data(), norm.size());
  }

  void push_value(const Value& v) {
    switch (v.type()) {
      case Value::Type::Null: duk_push_null(ctx_); break;
      case Value::Type::Bool: duk_push_boolean(ctx_, v.as_bool()); break;
      case Value::Type::Int: duk_push_number(ctx_, static_cast<double>(v.as_int())); break;
      case Value::Type::Double: duk_push_number(ctx_, v.as_double()); break;
      case Value::Type::String: duk_push_lstring(ctx_, v.as_string().data(), v.as_string().size()); break;
      case Value::Type::Vector: {
        duk_push_array(ctx_);
        const SmallVec& x = v.as_vector();
        for (int i = 0; i < x.n; ++i) {
          duk_push_number(ctx_, x.v[static_cast<size_t>(i)]);
          duk_put_prop_index(ctx_, -2, static_cast<duk_uarridx_t>(i));
        }
        break;
      }
      case Value::Type::List: {
        duk_push_array(ctx_);
        duk_uarridx_t i = 0;
        for (const auto& e : v.as_list()) {
          push_value(e);
          duk_put_prop_index(ctx_, -2, i++);
        }
        break;
      }
      case Value::Type::Map: {
        if (v.as_map().size() == 1 && v.as_map()[0].first == kXmlKey && v.as_map()[0].second.is_string() &&
            push_dom(v.as_map()[0].second.as_string()))
          break;
        duk_push_object(ctx_);
        for (const auto& [k, e] : v.as_map()) {
          push_value(e);
          duk_put_prop_lstring(ctx_, -2, k.data(), k.size());
        }
        break;
      }
    }
  }

  Value to_value(duk_idx_t idx, int depth) {
    idx = duk_normalize_index(ctx_, idx);
    switch (duk_get_type(ctx_, idx)) {
      case DUK_TYPE_NONE:
      case DUK_TYPE_UNDEFINED:
      case DUK_TYPE_NULL: return Value();
      case DUK_TYPE_BOOLEAN: return Value(duk_get_boolean(ctx_, idx) != 0);
      case DUK_TYPE_NUMBER: {
        double d = duk_get_number(ctx_, idx);
        if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 9e15) return Value(static_cast<int64_t>(d));
        return Value(d);
      }
      case DUK_TYPE_STRING: {
        duk_size_t n = 0;
        const char* s = duk_get_lstring(ctx_, idx, &n);
        return Value(std::string(s, n));
      }
      case DUK_TYPE_OBJECT: {
        if (depth > 32 || duk_is_function(ctx_, idx)) return Value();
        if (duk_get_prop_string(ctx_, idx, kXmlKey) && duk_is_string(ctx_, -1)) {
          Value v(ValueMap{{kXmlKey, Value(std::string(duk_get_string(ctx_, -1)))}});
          duk_pop(ctx_);
          return v;
        }
        duk_pop(ctx_);
        if (duk_is_array(ctx_, idx)) {
          ValueList l;
          duk_size_t n = duk_get_length(ctx_, idx);
          for (duk_size_t i = 0; i < n; ++i) {
            duk_get_prop_index(ctx_, idx, static_cast<duk_uarridx_t>(i));
            l.push_back(to_value(-1, depth + 1));
            duk_pop(ctx_);
          }
          return Value(std::move(l));
        }
        ValueMap m;
        duk_enum(ctx_, idx, DUK_ENUM_OWN_PROPERTIES_ONLY);
        while (duk_next(ctx_, -1, 1)) {
          std::string k = duk_safe_to_string(ctx_, -2);
          m.emplace_back(std::move(k), to_value(-1, depth + 1));
          duk_pop_2(ctx_);
        }
        duk_pop(ctx_);
        return Value(std::move(m));
      }
      default: return Value(std::string(duk_safe_to_string(ctx_, idx)));
    }
  }

  struct KeyHash {
    size_t operator()(const std::pair<const Expr*, Code>& k) const {
      return std::hash<const void*>()(k.first) ^ static_cast<size_t>(k.second);
    }
  };

  friend duk_ret_t js_tick(duk_context* ctx);

  SessionView view_;
  duk_context* ctx_ = nullptr;
  ScriptMeter meter_;
  const EventRec* event_ = nullptr;
  bool event_dirty_ = false;
  std::unordered_map<std::pair<const Expr*, Code>, duk_uarridx_t, KeyHash> cache_;
  size_t next_code_ = 0;
};

duk_ret_t js_in(duk_context* ctx) {
  const char* id = duk_safe_to_string(ctx, 0);
  duk_push_heap_stash(ctx);
  duk_get_prop_string(ctx, -1, "dm");
  auto* dm = static_cast<EcmaDataModel*>(duk_get_pointer(ctx, -1));
  duk_pop_2(ctx);
  duk_push_boolean(ctx, dm && dm->in_state(id));
  return 1;
}

duk_ret_t js_tick(duk_context* ctx) {
  duk_memory_functions f;
  duk_get_memory_functions(ctx, &f);
  auto* m = static_cast<ScriptMeter*>(f.udata);
  if (m->ticks_left > 0) {
    --m->ticks_left;
    duk_push_true(ctx);  // the rewritten loop tests read `tick() && (cond)`
    return 1;
  }
  m->spent = true;  // from now on every loop test and call throws: the evaluation unwinds
  return duk_error(ctx, DUK_ERR_RANGE_ERROR, "execution budget spent");
}

duk_ret_t js_instrument(duk_context* ctx) {
  duk_size_t n = 0;
  const char* s = duk_to_lstring(ctx, 0, &n);
  std::string out = instrument_ecmascript(std::string_view(s, n));
  duk_push_lstring(ctx, out.data(), out.size());
  return 1;
}

}  // namespace

std::unique_ptr<DataModel> make_ecma_datamodel(const SessionView& v) { return std::make_unique<EcmaDataModel>(v); }

}  // namespace kestrel::hcsm::detail
