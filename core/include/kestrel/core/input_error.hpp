// The one error type for bad input: a file (or stream, or command-line option) whose content is not
// what was expected. Every module's loader and parser throws it, or a type derived from it, so the
// CLI maps all of them to exit status 2 with one catch.
#pragma once

#include <stdexcept>
#include <string>

namespace kestrel::core {

struct InputError : std::runtime_error {
  /// `source`: a file path, "-" or "<stdin>", "--option", or another name a user recognises.
  /// `line`/`column`: 1-based; 0 when not applicable (then left out of the message).
  /// `expected`: what was expected, or what is wrong, in words a user can act on.
  InputError(std::string source, int line, int column, std::string expected);
  /// For errors with no position: "source: expected".
  InputError(std::string source, std::string expected);

  std::string source;
  int line = 0;
  int column = 0;
  std::string expected;  // without the location prefix
};

/// "source:line:column: expected" (line and column left out when 0).
std::string format_location(const std::string& source, int line, int column, const std::string& what);

}  // namespace kestrel::core
