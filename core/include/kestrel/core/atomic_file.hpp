// Outputs that are either complete or absent. `AtomicFile` writes to a temporary file beside the
// target and renames it over the target on `commit()` (after flushing to disk), so a run killed at
// any moment leaves the old file or the new one, never half of one; a destroyed, uncommitted
// AtomicFile removes its temporary. `LineLog` is the other kind of output: an append-only log of
// records, flushed after every line, so a kill loses at most the record being written.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace kestrel::core {

class AtomicFile {
 public:
  /// Creates `<target>.tmp-<pid>-<n>` in the target's folder. Throws std::runtime_error (naming the
  /// path and the system's reason) if it cannot be created.
  explicit AtomicFile(std::filesystem::path target);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(std::string_view bytes);
  /// The temporary file's path, for libraries that write a file by name (e.g. cv::imwrite,
  /// sqlite3_open); call commit() after they have closed it.
  const std::filesystem::path& temp_path() const { return temp_; }
  /// The temporary file's stream; null after commit(). Valid until commit() or destruction.
  std::FILE* stream() { return file_; }
  /// Flushes, fsyncs and renames over the target. Throws std::runtime_error on failure (the target
  /// is then untouched).
  void commit();

 private:
  std::filesystem::path target_, temp_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

/// Writes `bytes` to `target` through an AtomicFile.
void write_file_atomic(const std::filesystem::path& target, std::string_view bytes);

/// An append-only, line-buffered log (trace.jsonl, telemetry.csv as it flies). Each `line()` is
/// written and flushed to the operating system at once.
class LineLog {
 public:
  /// Truncates or creates `path`. Throws std::runtime_error on failure.
  explicit LineLog(const std::filesystem::path& path);
  ~LineLog();
  LineLog(const LineLog&) = delete;
  LineLog& operator=(const LineLog&) = delete;
  /// Writes `text` and a newline, then flushes.
  void line(std::string_view text);
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
};

}  // namespace kestrel::core
