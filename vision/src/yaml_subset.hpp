// A strict reader of the YAML that OpenCV's FileStorage writes (and ROS camera_info files use):
// an optional `%YAML:1.0` / `%YAML 1.x` line and `---`, block mappings and sequences by indentation,
// flow sequences and mappings (`[ 1., 0. ]`, `{ a: 1 }`, over several lines), plain, single- and
// double-quoted scalars, `!!tags` and comments. Anchors, aliases, multi-line plain scalars, block
// scalars (`|`, `>`) and several documents are refused.
//
// Why not cv::FileStorage: its YAML parser loops for ever on some malformed indentation (found by
// vision_camera_fuzzer: "   cols: 3\n  ddv-x\nd" never returns), and a camera or dictionary file is
// user input. This reader is linear in the input, bounded in depth and node count, and every error is
// a core::InputError with the line and column.
#pragma once

#include <string>
#include <vector>

namespace kestrel::vision::detail {

struct YamlNode {
  enum class Kind { Null, Scalar, Seq, Map };
  Kind kind = Kind::Null;
  std::string tag;    // without the leading "!!" or "!" (e.g. "opencv-matrix"); empty if none
  std::string text;   // Scalar: the value (quotes removed, escapes resolved)
  bool quoted = false;
  int line = 0;       // 1-based line where the node starts
  std::vector<YamlNode> items;   // Seq: the items; Map: the values, in order
  std::vector<std::string> keys; // Map: the keys, in order (unique)

  bool is_map() const { return kind == Kind::Map; }
  bool is_seq() const { return kind == Kind::Seq; }
  bool is_scalar() const { return kind == Kind::Scalar; }
  /// The value under `key` of a map, or nullptr (also when this is not a map).
  const YamlNode* find(const std::string& key) const;
  /// A plain scalar that is a decimal integer fitting in a long long.
  bool is_int() const;
  /// A plain scalar that is a number (integer, decimal, exponent, .inf, .nan).
  bool is_number() const;
  long long as_int() const;   // precondition: is_int()
  double as_number() const;   // precondition: is_number()
};

/// Parses `text` (named `source` in errors). Throws core::InputError (source, line, column, what).
/// Limits: nesting depth 64, 1,000,000 nodes.
YamlNode parse_yaml(const std::string& text, const std::string& source);

}  // namespace kestrel::vision::detail
