// Where a chart may read files from, and how much: the src attributes of <data>, <script> and
// <invoke> (and <invoke srcexpr> at run time) resolve against the chart's folder, and the result —
// after "..", symbolic links and a "file:" prefix are resolved — must lie inside one of the roots
// (the top chart's folder and the folders the user allowed), be a regular file (not /dev/zero, a
// FIFO or a folder) and be at most `max_bytes` long. Read once, bounded, even if the file grows.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace kestrel::hcsm::detail {

struct FileAccess {
  std::vector<std::filesystem::path> roots;  // canonical folders
  std::uintmax_t max_bytes = 16u << 20;
};

/// The roots for a chart loaded from `chart_dir` with the user's `allowed` folders (canonical).
FileAccess make_file_access(const std::filesystem::path& chart_dir, const std::vector<std::filesystem::path>& allowed,
                            std::uintmax_t max_bytes);

/// `ref` without a "file:" prefix, relative to `base_dir` when relative.
std::filesystem::path resolve_ref(std::string ref, const std::string& base_dir);

/// Throws std::runtime_error (the reason, naming the file) when `p` resolves outside every root.
void check_inside(const FileAccess& access, const std::filesystem::path& p);

/// Reads `p`: a regular file of at most `max_bytes` (std::runtime_error with the reason otherwise).
std::string read_bounded(const std::filesystem::path& p, std::uintmax_t max_bytes);

/// check_inside, then read_bounded with the access's limit.
std::string read_allowed(const FileAccess& access, const std::filesystem::path& p);

}  // namespace kestrel::hcsm::detail
