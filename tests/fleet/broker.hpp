// A real mosquitto broker for the fleet-bus tests: on a loopback port found free at run time, with
// its configuration and persistence in a fresh temporary folder; killed (SIGKILL, as a crash) and
// restarted on the same port. `user root` keeps a broker started as root from switching to user
// mosquitto, who could not write the folder (for any other user the line has no effect). Skips nothing: a missing /usr/sbin/mosquitto fails the test.
#pragma once

#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>

namespace kestrel::fleet::test {

inline std::uint16_t free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(s);
  return ntohs(a.sin_port);
}

inline bool port_open(std::uint16_t port) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(port);
  const bool ok = ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  ::close(s);
  return ok;
}

/// Polls `cond` every 10 ms for up to `seconds` (wall time: this is a test of network plumbing).
template <class F>
bool eventually(F cond, double seconds = 10) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return cond();
}

class Broker {
 public:
  Broker() : port_(free_port()) {
    dir_ = std::filesystem::temp_directory_path() / ("kestrel-fleet-" + std::to_string(::getpid()) + "-" + std::to_string(port_));
    std::filesystem::create_directories(dir_);
    std::ofstream(dir_ / "mosquitto.conf") << "listener " << port_ << " 127.0.0.1\n"
                                           << "allow_anonymous true\nuser root\npersistence true\npersistence_location "
                                           << dir_.string() << "/\nautosave_interval 1\nmax_queued_messages 100000\nset_tcp_nodelay true\n"
                                           << "log_dest file " << dir_.string() << "/mosquitto.log\n";
    start();
  }
  ~Broker() {
    kill();
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::uint16_t port() const { return port_; }
  /// The broker's saved sessions (written every second while it runs).
  std::filesystem::path db() const { return dir_ / "mosquitto.db"; }
  void start() {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execl("/usr/sbin/mosquitto", "mosquitto", "-c", (dir_ / "mosquitto.conf").c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    if (!eventually([&] { return port_open(port_); }, 10)) throw std::runtime_error("mosquitto did not start");
  }
  /// SIGKILL: the broker crashes (what it had not saved is gone).
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  std::uint16_t port_;
  std::filesystem::path dir_;
  pid_t pid_ = -1;
};

}  // namespace kestrel::fleet::test
