// Symbol interning for chronicle values.
#include "kestrel/reasoning/symbols.hpp"

namespace kestrel::reasoning {

Symbol SymbolTable::intern(std::string_view text) {
  if (auto it = ids_.find(text); it != ids_.end()) return it->second;
  texts_.emplace_back(text);
  auto id = static_cast<Symbol>(texts_.size() - 1);
  ids_.emplace(texts_.back(), id);
  return id;
}

Symbol SymbolTable::find(std::string_view text) const {
  auto it = ids_.find(text);
  return it == ids_.end() ? kNoSymbol : it->second;
}

}  // namespace kestrel::reasoning
