// The native ("kestrel") datamodel and the null datamodel: compiled expressions over typed slots.
// The null datamodel is the native one without variables (only In() and literals compile).
#include <fstream>
#include <sstream>

#include "datamodel.hpp"
#include "native/eval.hpp"

namespace kestrel::hcsm::detail {
namespace {

class NativeDataModel final : public DataModel {
 public:
  explicit NativeDataModel(const SessionView& v) : view_(v), mod_(v.model->native) {
    vars_.resize(mod_.var_names.size());
    env_.vars = vars_.data();
    env_.active = v.active;
    env_.sessionid = &view_.sessionid;
    env_.name = &view_.name;
  }

  void declare(const DataDecl&) override {}

  void initialize(const DataDecl& d, const Value* override) override {
    Value& slot = vars_[static_cast<size_t>(d.slot)];
    if (override) {
      slot = *override;
      return;
    }
    if (d.expr) {
      slot = evaluate(d.expr);
    } else if (d.has_inline) {
      slot = content_value(d.inline_text);
    } else if (!d.src.empty()) {
      slot = content_value(read_data_src(*view_.model, d));
    }
  }

  void set_event(const EventRec* e) override { env_.event = e; }

  Value evaluate(const Expr& e) override {
    try {
      return native::eval(mod_, mod_.exprs[static_cast<size_t>(e.native)], env_);
    } catch (const native::EvalError& err) {
      throw ExecError(err.what());
    }
  }

  bool condition(const Expr& e) override { return evaluate(e).truthy(); }

  void assign(const Expr& location, const Expr& expr) override { assign_value(location, evaluate(expr)); }

  void assign_value(const Expr& location, const Value& v) override {
    try {
      native::assign(vars_[static_cast<size_t>(location.native)], v,
                     mod_.var_names[static_cast<size_t>(location.native)]);
    } catch (const native::EvalError& err) {
      throw ExecError(err.what());
    }
  }

  void script(const Expr& body) override {
    try {
      for (const auto& stmt : mod_.scripts[static_cast<size_t>(body.native)]) {
        Value v = native::eval(mod_, stmt.expr, env_);
        if (stmt.target_slot >= 0)
          native::assign(vars_[static_cast<size_t>(stmt.target_slot)], std::move(v),
                         mod_.var_names[static_cast<size_t>(stmt.target_slot)]);
      }
    } catch (const native::EvalError& err) {
      throw ExecError(err.what());
    }
  }

  std::vector<Value> iterate(const Expr& array) override {
    Value v = evaluate(array);
    std::vector<Value> out;
    if (v.is_list()) {
      out = v.as_list();
    } else if (v.is_vector()) {
      for (int i = 0; i < v.as_vector().n; ++i) out.emplace_back(v.as_vector().v[static_cast<size_t>(i)]);
    } else if (v.is_map()) {
      for (const auto& [k, x] : v.as_map()) out.push_back(x);
    } else {
      throw ExecError(std::string("<foreach> array is a ") + type_name(v.type()) + ", not a list or vector");
    }
    return out;
  }

  Value content_value(const std::string& text) override {
    try {
      return Value::from_json(text);
    } catch (const std::exception&) {
      // Not JSON: the text itself, whitespace-normalised at the ends.
      size_t b = text.find_first_not_of(" \t\r\n"), e = text.find_last_not_of(" \t\r\n");
      return b == std::string::npos ? Value(std::string()) : Value(text.substr(b, e - b + 1));
    }
  }

  bool is_location(const Expr& location) override { return location.native >= 0; }

  std::optional<Value> variable(std::string_view name) const override {
    int slot = mod_.find_var(name);
    if (slot < 0) return std::nullopt;
    return vars_[static_cast<size_t>(slot)];
  }

 private:
  SessionView view_;
  const native::Module& mod_;
  std::vector<Value> vars_;
  native::Env env_;
};

}  // namespace

std::unique_ptr<DataModel> make_native_datamodel(const SessionView& v) { return std::make_unique<NativeDataModel>(v); }
std::unique_ptr<DataModel> make_null_datamodel(const SessionView& v) { return std::make_unique<NativeDataModel>(v); }

}  // namespace kestrel::hcsm::detail
