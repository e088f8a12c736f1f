// Interned symbols: the values chronicle events carry (car ids, road ids, crossing ids, directions).
// A `Symbol` is a small integer that compares and hashes in one instruction; the table maps it back to
// its text. One table per pipeline; it only grows (a stream's vocabulary of ids is bounded in practice
// by the number of cars, roads and crossings it has seen).
#pragma once

#include <cstdint>
#include <deque>
#include <string>
#include <string_view>
#include <unordered_map>

namespace kestrel::reasoning {

using Symbol = std::uint32_t;
inline constexpr Symbol kNoSymbol = 0xffffffffu;

class SymbolTable {
 public:
  /// The symbol for `text`, creating it on first use.
  Symbol intern(std::string_view text);
  /// The symbol for `text` or kNoSymbol when it was never interned.
  Symbol find(std::string_view text) const;
  /// The text of a symbol made by this table (precondition: s < size()).
  const std::string& text(Symbol s) const { return texts_[s]; }
  std::size_t size() const { return texts_.size(); }

 private:
  std::deque<std::string> texts_;  // deque: stable addresses for the string_view keys
  std::unordered_map<std::string_view, Symbol> ids_;
};

}  // namespace kestrel::reasoning
