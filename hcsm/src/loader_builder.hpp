// Private to the loader's sources: the SCXML loader's Builder, which turns a pugixml document into a
// validated detail::Model, and the small XML helpers its parts share (namespaces, local names,
// whitespace lists, byte offset -> line:col). Its work is split in three files: loader.cpp walks the
// document's states and transitions; loader_content.cpp reads executable content, <data>, <invoke>,
// <content>/<param> and resolves src attributes to files inside the allowed folders; loader_resolve.cpp
// resolves transition targets, checks they are consistent and compiles the native/null datamodels'
// expressions. Every problem is a LoadError naming file:line:col.
#pragma once

#include <pugixml.hpp>

#include <algorithm>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "kestrel/hcsm/chart.hpp"
#include "model.hpp"
#include "native/compiler.hpp"

namespace kestrel::hcsm::detail::loader {

inline constexpr const char* kScxmlNs = "http://www.w3.org/2005/07/scxml";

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

std::string local_name(const char* n);
std::string ns_of(pugi::xml_node n);
bool is_scxml_element(pugi::xml_node n);
std::vector<std::string> split_ws(std::string_view s);
std::string trim(std::string_view s);

class Builder {
 public:
  Builder(std::string file, std::string_view text, std::string base_dir, const LoadOptions& opts)
      : file_(std::move(file)), pos_(text), base_dir_(std::move(base_dir)), opts_(opts) {}

  std::unique_ptr<Model> build(pugi::xml_node root);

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

  // ---- the document walk: attributes, states, transitions (loader.cpp) ----

  void check_attrs(pugi::xml_node n, std::initializer_list<const char*> allowed);
  Expr expr_attr(pugi::xml_node n, const char* attr);
  void exclusive(pugi::xml_node n, const char* a, const char* b);
  int add_state(int parent, StateKind kind, pugi::xml_node n);

  /// Guards the recursive descent against absurdly deep documents (stack exhaustion).
  struct DepthGuard {
    DepthGuard(Builder& b, pugi::xml_node n) : b_(b) {
      if (++b_.depth_ > kMaxDepth) b_.fail(n, "elements nested deeper than " + std::to_string(kMaxDepth));
    }
    ~DepthGuard() { --b_.depth_; }
    Builder& b_;
  };
  static constexpr int kMaxDepth = 200;

  void build_children(int idx, pugi::xml_node node);
  void finish_state(int idx, pugi::xml_node n, pugi::xml_attribute initial_attr);
  int add_transition(int source, pugi::xml_node t);
  // ---- executable content, data, invoke and src files (loader_content.cpp) ----

  DataDecl build_data(pugi::xml_node d);
  bool has_content(pugi::xml_node n);
  std::string inner_text(pugi::xml_node n);

  /// The file a src attribute names, checked to lie inside the folders the chart may read.
  std::string resolve_src(pugi::xml_node n, std::string s);
  Content build_content(pugi::xml_node c);
  Param build_param(pugi::xml_node p);
  std::vector<Expr> namelist(pugi::xml_node n);
  Invoke build_invoke(pugi::xml_node n);
  Block build_block(pugi::xml_node n);
  Action build_action(pugi::xml_node c);

  // ---- target resolution and expression compilation (loader_resolve.cpp) ----

  struct PendingTargets {
    int transition;
    std::vector<std::string> ids;
    int line, col;
  };

  /// State index by id through a hash index (built once all states exist, rebuilt if more were
  /// added): a linear scan here made loading a flat chart of n states O(n^2) (200k states: > 20 s).
  int find_state(std::string_view id);

  bool is_desc(int a, int b) const;  // b is a proper descendant of a

  void resolve();

  /// Several targets must be compatible: no two in exclusive regions of one compound state.
  void check_consistent(const Transition& t);

  // Expression compilation (native and null datamodels).
  enum class Kind { Value, Cond, Location, Script };

  void compile(Expr& e, Kind k, native::Compiler& c);
  void compile_block(Block& b, native::Compiler& c);
  void compile_params(std::vector<Param>& ps, native::Compiler& c);
  void compile_all();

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

}  // namespace kestrel::hcsm::detail::loader
