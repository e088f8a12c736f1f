#include "kestrel/core/input_error.hpp"

#include <utility>

namespace kestrel::core {

std::string format_location(const std::string& source, int line, int column, const std::string& what) {
  std::string s = source.empty() ? std::string("<input>") : source;
  if (line > 0) {
    s += ':' + std::to_string(line);
    if (column > 0) s += ':' + std::to_string(column);
  }
  s += ": ";
  s += what;
  return s;
}

InputError::InputError(std::string source_, int line_, int column_, std::string expected_)
    : std::runtime_error(format_location(source_, line_, column_, expected_)),
      source(std::move(source_)),
      line(line_),
      column(column_),
      expected(std::move(expected_)) {}

InputError::InputError(std::string source_, std::string expected_)
    : InputError(std::move(source_), 0, 0, std::move(expected_)) {}

}  // namespace kestrel::core
