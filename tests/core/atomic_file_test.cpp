#include "kestrel/core/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <fstream>
#include <sstream>

namespace kestrel::core {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("kestrel_core_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int files_in(const fs::path& d) {
  int n = 0;
  for ([[maybe_unused]] auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

}  // namespace

TEST(AtomicFile, TheTargetChangesOnlyOnCommit) {
  auto d = fresh_dir("commit");
  write_file_atomic(d / "summary.json", "old");
  {
    AtomicFile f(d / "summary.json");
    f.write("new content");
    EXPECT_EQ(slurp(d / "summary.json"), "old");
    f.commit();
  }
  EXPECT_EQ(slurp(d / "summary.json"), "new content");
  EXPECT_EQ(files_in(d), 1);
}

TEST(AtomicFile, AnAbandonedWriteLeavesTheOldFileAndNoTemporary) {
  auto d = fresh_dir("abandon");
  write_file_atomic(d / "out.geojson", "complete");
  {
    AtomicFile f(d / "out.geojson");
    f.write("half of a");
  }
  EXPECT_EQ(slurp(d / "out.geojson"), "complete");
  EXPECT_EQ(files_in(d), 1);
}

TEST(AtomicFile, AProcessKilledMidWriteLeavesTheOldFile) {
  auto d = fresh_dir("kill");
  write_file_atomic(d / "out.txt", "complete");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    AtomicFile f(d / "out.txt");
    f.write(std::string(1 << 20, 'x'));
    char c = 1;
    (void)!::write(ready[1], &c, 1);
    for (;;) ::pause();
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_EQ(slurp(d / "out.txt"), "complete");
}

TEST(AtomicFile, ACreateInAMissingFolderIsAnErrorNamingThePath) {
  try {
    AtomicFile f("/nonexistent-kestrel-dir/x.json");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-kestrel-dir/x.json"), std::string::npos);
  }
}

TEST(LineLog, EveryLineIsOnDiskAsSoonAsItIsWritten) {
  auto d = fresh_dir("log");
  LineLog log(d / "trace.jsonl");
  log.line("{\"a\":1}");
  EXPECT_EQ(slurp(d / "trace.jsonl"), "{\"a\":1}\n");
  log.line("{\"a\":2}");
  EXPECT_EQ(slurp(d / "trace.jsonl"), "{\"a\":1}\n{\"a\":2}\n");
}

}  // namespace kestrel::core
