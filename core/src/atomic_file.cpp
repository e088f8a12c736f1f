#include "kestrel/core/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace kestrel::core {
namespace {

std::atomic<unsigned> g_counter{0};

[[noreturn]] void fail(const std::string& what, const std::filesystem::path& p, int err) {
  throw std::runtime_error(what + " " + p.string() + ": " + std::strerror(err));
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  temp_ = target_;
  temp_ += ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter++);
  file_ = std::fopen(temp_.c_str(), "wb");
  if (!file_) fail("cannot create", temp_, errno);
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
}

void AtomicFile::write(std::string_view bytes) {
  if (!file_) throw std::logic_error("AtomicFile::write after commit");
  if (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    fail("cannot write", temp_, errno);
}

void AtomicFile::commit() {
  if (committed_) return;
  if (file_) {
    if (std::fflush(file_) != 0) fail("cannot write", temp_, errno);
    ::fsync(::fileno(file_));
    if (std::fclose(file_) != 0) {
      file_ = nullptr;
      fail("cannot close", temp_, errno);
    }
    file_ = nullptr;
  }
  if (std::rename(temp_.c_str(), target_.c_str()) != 0) fail("cannot rename over", target_, errno);
  committed_ = true;
}

void write_file_atomic(const std::filesystem::path& target, std::string_view bytes) {
  AtomicFile f(target);
  f.write(bytes);
  f.commit();
}

LineLog::LineLog(const std::filesystem::path& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "wb");
  if (!file_) fail("cannot create", path, errno);
}

LineLog::~LineLog() {
  if (file_) std::fclose(file_);
}

void LineLog::line(std::string_view text) {
  std::fwrite(text.data(), 1, text.size(), file_);
  std::fputc('\n', file_);
  std::fflush(file_);
}

}  // namespace kestrel::core
