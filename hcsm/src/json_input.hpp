// Reading JSON input files of the hcsm tools (event scripts, declared bindings) with LoadErrors that
// name file:line:col: a parse error at the byte nlohmann-json reports.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>
#include <utility>

#include "kestrel/hcsm/chart.hpp"

namespace kestrel::hcsm::detail {

/// 1-based line and column of byte offset `byte` in `text`.
inline std::pair<int, int> line_col(std::string_view text, size_t byte) {
  int line = 1, col = 1;
  for (size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

/// Parses `text`; a syntax error is a LoadError "src:line:col: JSON: parse error ...".
inline nlohmann::ordered_json parse_json_input(std::string_view text, const std::string& src) {
  try {
    return nlohmann::ordered_json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    auto [l, c] = line_col(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string msg = e.what();
    if (auto p = msg.find("parse error"); p != std::string::npos) msg = msg.substr(p);
    throw LoadError(src, l, c, "JSON: " + msg);
  }
}

}  // namespace kestrel::hcsm::detail
