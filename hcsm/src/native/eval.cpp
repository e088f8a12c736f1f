// Tree-walking evaluator for compiled native expressions. Scalars and vectors never allocate.
#include "native/eval.hpp"

#include <cmath>

namespace kestrel::hcsm::detail::native {
namespace {

[[noreturn]] void fail(const std::string& m) { throw EvalError(m); }

double num(const Value& v, const char* what) {
  if (v.is_int()) return static_cast<double>(v.as_int());
  if (v.is_double()) return v.as_double();
  if (v.is_bool()) return v.as_bool() ? 1.0 : 0.0;
  fail(std::string(what) + ": expected a number, got " + type_name(v.type()));
}

Value arith(Op op, const Value& a, const Value& b) {
  if (a.is_int() && b.is_int()) {
    int64_t x = a.as_int(), y = b.as_int();
    switch (op) {
      case Op::Add: return Value(x + y);
      case Op::Sub: return Value(x - y);
      case Op::Mul: return Value(x * y);
      case Op::Div:
        if (y == 0) fail("integer division by zero");
        return Value(x / y);
      case Op::Mod:
        if (y == 0) fail("integer modulo by zero");
        return Value(x % y);
      default: break;
    }
  }
  if (op == Op::Add && a.is_string() && b.is_string()) return Value(a.as_string() + b.as_string());
  if (op == Op::Add && (a.is_string() || b.is_string())) return Value(a.to_display() + b.to_display());
  if (a.is_vector() || b.is_vector()) {
    if (a.is_vector() && b.is_vector()) {
      const SmallVec &x = a.as_vector(), &y = b.as_vector();
      if (x.n != y.n) fail("vector sizes differ");
      if (op != Op::Add && op != Op::Sub) fail("vectors only add and subtract elementwise");
      SmallVec r = x;
      for (int i = 0; i < x.n; ++i) r.v[i] = op == Op::Add ? x.v[i] + y.v[i] : x.v[i] - y.v[i];
      return Value(r);
    }
    const SmallVec& x = a.is_vector() ? a.as_vector() : b.as_vector();
    double s = num(a.is_vector() ? b : a, "vector scaling");
    if (op != Op::Mul && !(op == Op::Div && a.is_vector())) fail("vector and number: only * and /");
    SmallVec r = x;
    for (int i = 0; i < x.n; ++i) r.v[i] = op == Op::Mul ? x.v[i] * s : x.v[i] / s;
    return Value(r);
  }
  double x = num(a, "arithmetic"), y = num(b, "arithmetic");
  switch (op) {
    case Op::Add: return Value(x + y);
    case Op::Sub: return Value(x - y);
    case Op::Mul: return Value(x * y);
    case Op::Div: return Value(x / y);
    case Op::Mod: return Value(std::fmod(x, y));
    default: break;
  }
  fail("bad arithmetic");
}

bool less(const Value& a, const Value& b) {
  if (a.is_string() && b.is_string()) return a.as_string() < b.as_string();
  if (a.is_int() && b.is_int()) return a.as_int() < b.as_int();
  return num(a, "comparison") < num(b, "comparison");
}

bool equal(const Value& a, const Value& b) {
  if (a.is_number() && b.is_number()) {
    if (a.is_int() && b.is_int()) return a.as_int() == b.as_int();
    return a.as_double() == b.as_double();
  }
  return a == b;
}

Value builtin(Builtin b, const Value* args, int n) {
  switch (b) {
    case Builtin::Abs:
      if (args[0].is_int()) return Value(args[0].as_int() < 0 ? -args[0].as_int() : args[0].as_int());
      return Value(std::fabs(num(args[0], "abs")));
    case Builtin::Min:
    case Builtin::Max: {
      Value best = args[0];
      for (int i = 1; i < n; ++i) {
        bool l = less(args[i], best);
        if (b == Builtin::Min ? l : less(best, args[i])) best = args[i];
      }
      return best;
    }
    case Builtin::Sqrt: return Value(std::sqrt(num(args[0], "sqrt")));
    case Builtin::Floor: return Value(std::floor(num(args[0], "floor")));
    case Builtin::Ceil: return Value(std::ceil(num(args[0], "ceil")));
    case Builtin::Round: return Value(std::round(num(args[0], "round")));
    case Builtin::Clamp: {
      double x = num(args[0], "clamp"), lo = num(args[1], "clamp"), hi = num(args[2], "clamp");
      return Value(x < lo ? lo : x > hi ? hi : x);
    }
    case Builtin::Vec: {
      SmallVec v;
      v.n = static_cast<uint8_t>(n);
      for (int i = 0; i < n; ++i) v.v[static_cast<size_t>(i)] = num(args[i], "vec");
      return Value(v);
    }
    case Builtin::Int:
      if (args[0].is_string()) {
        try {
          return Value(static_cast<int64_t>(std::stoll(args[0].as_string())));
        } catch (...) {
          fail("int(): not an integer: '" + args[0].as_string() + "'");
        }
      }
      return Value(static_cast<int64_t>(num(args[0], "int")));
    case Builtin::Double:
      if (args[0].is_string()) {
        try {
          return Value(std::stod(args[0].as_string()));
        } catch (...) {
          fail("double(): not a number: '" + args[0].as_string() + "'");
        }
      }
      return Value(num(args[0], "double"));
    case Builtin::Bool: return Value(args[0].truthy());
    case Builtin::Str: return Value(args[0].to_display());
    case Builtin::Len:
      if (args[0].is_string()) return Value(static_cast<int64_t>(args[0].as_string().size()));
      if (args[0].is_vector()) return Value(static_cast<int64_t>(args[0].as_vector().n));
      if (args[0].is_list()) return Value(static_cast<int64_t>(args[0].as_list().size()));
      if (args[0].is_map()) return Value(static_cast<int64_t>(args[0].as_map().size()));
      fail(std::string("len(): not a string, vector or list: ") + type_name(args[0].type()));
    case Builtin::IsNull: return Value(args[0].is_null());
  }
  fail("bad builtin");
}

Value index_of(const Value& base, const Value& idx) {
  if (!idx.is_int()) fail("index must be an integer");
  int64_t i = idx.as_int();
  if (base.is_vector()) {
    const SmallVec& v = base.as_vector();
    if (i < 0 || i >= v.n) fail("vector index out of range");
    return Value(v.v[static_cast<size_t>(i)]);
  }
  if (base.is_list()) {
    const ValueList& l = base.as_list();
    if (i < 0 || static_cast<size_t>(i) >= l.size()) fail("list index out of range");
    return l[static_cast<size_t>(i)];
  }
  fail(std::string("cannot index a ") + type_name(base.type()));
}

}  // namespace

Value eval(const Module& m, int idx, const Env& env) {
  const Node& n = m.nodes[static_cast<size_t>(idx)];
  switch (n.op) {
    case Op::Const: return n.k;
    case Op::Var: return env.vars[n.index];
    case Op::SignalD: return Value(*static_cast<const double*>(n.ptr));
    case Op::SignalB: return Value(*static_cast<const bool*>(n.ptr));
    case Op::SignalI: return Value(*static_cast<const int64_t*>(n.ptr));
    case Op::Call:
    case Op::Builtin: {
      Value args[8];
      for (int i = 0; i < n.nargs; ++i)
        args[i] = eval(m, m.args[static_cast<size_t>(n.first_arg + i)], env);
      if (n.op == Op::Builtin) return builtin(static_cast<Builtin>(n.sub), args, n.nargs);
      try {
        return m.functions[static_cast<size_t>(n.index)](
            std::span<const Value>(args, static_cast<size_t>(n.nargs)));
      } catch (const EvalError&) {
        throw;
      } catch (const std::exception& e) {
        fail(m.function_names[static_cast<size_t>(n.index)] + "(): " + e.what());
      }
    }
    case Op::Neg: {
      Value a = eval(m, n.a, env);
      if (a.is_int()) return Value(-a.as_int());
      if (a.is_vector()) {
        SmallVec v = a.as_vector();
        for (int i = 0; i < v.n; ++i) v.v[static_cast<size_t>(i)] = -v.v[static_cast<size_t>(i)];
        return Value(v);
      }
      return Value(-num(a, "negation"));
    }
    case Op::Not: return Value(!eval(m, n.a, env).truthy());
    case Op::Add:
    case Op::Sub:
    case Op::Mul:
    case Op::Div:
    case Op::Mod: return arith(n.op, eval(m, n.a, env), eval(m, n.b, env));
    case Op::Eq: return Value(equal(eval(m, n.a, env), eval(m, n.b, env)));
    case Op::Ne: return Value(!equal(eval(m, n.a, env), eval(m, n.b, env)));
    case Op::Lt: return Value(less(eval(m, n.a, env), eval(m, n.b, env)));
    case Op::Le: return Value(!less(eval(m, n.b, env), eval(m, n.a, env)));
    case Op::Gt: return Value(less(eval(m, n.b, env), eval(m, n.a, env)));
    case Op::Ge: return Value(!less(eval(m, n.a, env), eval(m, n.b, env)));
    case Op::And: return Value(eval(m, n.a, env).truthy() && eval(m, n.b, env).truthy());
    case Op::Or: return Value(eval(m, n.a, env).truthy() || eval(m, n.b, env).truthy());
    case Op::Cond: return eval(m, n.a, env).truthy() ? eval(m, n.b, env) : eval(m, n.c, env);
    case Op::In: return Value(env.active && env.active[n.index] != 0);
    case Op::EventField: {
      if (!env.event) return Value();
      const EventRec& e = *env.event;
      switch (static_cast<EventField>(n.sub)) {
        case EventField::Name: return Value(e.name);
        case EventField::Type: return Value(to_string(e.type));
        case EventField::SendId: return Value(e.sendid);
        case EventField::Origin: return Value(e.origin);
        case EventField::OriginType: return Value(std::string_view(e.origintype));
        case EventField::InvokeId: return Value(e.invokeid);
        case EventField::Data: return e.data;
      }
      return Value();
    }
    case Op::Member: {
      Value base = eval(m, n.a, env);
      const std::string& key = n.k.as_string();
      if (base.is_vector() && key.size() == 1) {
        static const char kAxes[] = "xyzw";
        for (int i = 0; i < 4; ++i)
          if (key[0] == kAxes[i]) {
            if (i >= base.as_vector().n) fail("vector has no member '" + key + "'");
            return Value(base.as_vector().v[static_cast<size_t>(i)]);
          }
      }
      const Value* v = base.find(key);
      if (!v) fail("no member '" + key + "' in a " + type_name(base.type()));
      return *v;
    }
    case Op::Index: return index_of(eval(m, n.a, env), eval(m, n.b, env));
    case Op::SessionId: return env.sessionid ? Value(*env.sessionid) : Value();
    case Op::ChartName: return env.name ? Value(*env.name) : Value();
  }
  fail("bad node");
}

void assign(Value& var, Value v, const std::string& var_name) {
  if (var.is_null() || v.type() == var.type()) {
    var = std::move(v);
    return;
  }
  if (var.is_double() && v.is_int()) {
    var = Value(v.as_double());
    return;
  }
  if (var.is_int() && v.is_double() && std::floor(v.as_double()) == v.as_double() &&
      std::fabs(v.as_double()) < 9.2e18) {
    var = Value(static_cast<int64_t>(v.as_double()));
    return;
  }
  fail("cannot assign a " + std::string(type_name(v.type())) + " to " + var_name + ", a " +
       type_name(var.type()));
}

}  // namespace kestrel::hcsm::detail::native
