// The chronicle language: a chronicle is a set of event patterns with variables, a simple temporal
// network (STN) over the patterns' time points, non-occurrence windows and a report clause. Files are
// parsed at run time (grammar in docs/CHRONICLES.md); every error names file:line:col and what was
// expected. A recognised chronicle is itself an event (its name, its parameters) that other chronicles
// of the same set may use.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "kestrel/core/input_error.hpp"
#include "kestrel/reasoning/symbols.hpp"

namespace kestrel::reasoning {

inline constexpr int kMaxArgs = 6;     // arguments of one event
inline constexpr int kMaxVars = 16;    // variables of one chronicle
inline constexpr int kMaxPoints = 16;  // time points of one chronicle
inline constexpr int kMaxPatterns = 12;
inline constexpr int kMaxWindows = 8;
inline constexpr int kMaxChronicleNesting = 32;  // chronicles using chronicles, this deep at most

/// A chronicle file that does not load: `file:line:col: message` (a core::InputError, so the CLI's one
/// catch maps it to exit status 2).
struct ChronicleError : core::InputError {
  ChronicleError(const std::string& file, int line, int col, const std::string& msg)
      : core::InputError(file, line, col, msg), col(col) {}
  int col;
};

struct SourceLoc {
  int line = 1, col = 1;
};

/// An argument of an event pattern: a variable (?x) or a constant symbol.
struct Term {
  bool is_var = false;
  std::uint8_t var = 0;  // index into Chronicle::var_names when is_var
  Symbol constant = kNoSymbol;
};

/// `event NAME(args) at tP` (primitive or chronicle event, time point tP = the event's end) or
/// `event NAME(args) from tS to tE` (tS/tE = the recognised chronicle's start and end).
struct Pattern {
  Symbol name = kNoSymbol;
  std::string name_text;
  std::uint8_t arity = 0;
  std::array<Term, kMaxArgs> args{};
  int start_point = -1;  // only for `from ... to ...`
  int end_point = -1;    // the arrival time point
  SourceLoc loc;
};

/// `no NAME(args) in [tA + a, tB + b]` — brackets may be open: `(` / `)`.
struct Window {
  Pattern forbidden;  // its time points are unused
  int a_point = -1, b_point = -1;
  double a_offset = 0, b_offset = 0;
  bool a_open = false, b_open = false;
  SourceLoc loc;
};

/// A field of the recognised event: a time (`t_start = t1`) or a constant (`reason = "crossing"`).
struct ReportField {
  std::string name;
  int point = -1;    // time field when >= 0
  std::string text;  // constant field otherwise
};

struct Chronicle {
  std::string name;
  Symbol name_symbol = kNoSymbol;
  bool is_private = false;  // recognised, usable by other chronicles, not reported
  std::string file;
  SourceLoc loc;
  std::vector<std::string> var_names;     // without the '?'
  std::vector<std::uint8_t> params;       // variable indices of the parameters, in order
  std::vector<std::string> point_names;
  std::vector<bool> point_is_arrival;     // the end point of some pattern: set when an event arrives
  std::vector<Pattern> patterns;
  std::vector<Window> windows;
  std::vector<ReportField> report;
  /// Minimal STN: dist[i][j] is the largest allowed t_j - t_i (+inf when unbounded).
  std::vector<std::vector<double>> dist;
  /// Time points that give the event's start and end when used by other chronicles.
  int start_point = 0, end_point = 0;
  /// Index of chronicles (in the set) whose recognitions this one uses, for layering.
  std::vector<int> uses;
};

/// Arity of each primitive event the stream can produce; chronicles may only use these and the names
/// of chronicles of the same set.
using Vocabulary = std::map<std::string, int, std::less<>>;

/// All chronicles loaded for one engine, in dependency order (used chronicles first).
struct ChronicleSet {
  std::vector<Chronicle> chronicles;
};

/// Parses chronicle text. `file` is only used in messages. Adds to `set` (so several files can be
/// loaded into one set); symbols for names and constants go into `symbols`. Throws ChronicleError.
void parse_chronicles(std::string_view text, const std::string& file, const Vocabulary& vocabulary,
                      SymbolTable& symbols, ChronicleSet& set);

/// Reads and parses a file; a file that cannot be read throws ChronicleError with line 0.
void load_chronicle_file(const std::string& path, const Vocabulary& vocabulary, SymbolTable& symbols,
                         ChronicleSet& set);

/// Checks the whole set after all files are loaded: every used chronicle defined, no cycles; orders
/// the set so used chronicles come first. Throws ChronicleError at the offending use.
void finalize_chronicles(ChronicleSet& set, const Vocabulary& vocabulary);

}  // namespace kestrel::reasoning
