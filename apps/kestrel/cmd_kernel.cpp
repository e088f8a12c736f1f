// kestrel kernel run|node: the control kernel's nodes (flight, deliberative, vision) as separate
// processes linked over TCP (or UDP) on loopback, or as threads of one process (kernel/include/kestrel/kernel/nodes.hpp).
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/hcsm/chart.hpp"
#include "kestrel/kernel/link/tcp.hpp"
#include "kestrel/kernel/link/udp.hpp"
#include "kestrel/kernel/nodes.hpp"

extern char** environ;

namespace kestrel::cli {

namespace {

constexpr const char* kHelp = R"(usage: kestrel kernel run --config FILE
       kestrel kernel node --config FILE --role flight|deliberative|vision [--link-port P] [--vision-port P]

run    starts the control kernel's nodes — flight (vehicle simulator, EKF, flight-mode chart,
       failsafes), deliberative (flight command server) and vision — as separate processes linked
       over TCP on 127.0.0.1 ("processes": true, default; "transport": "udp" for UDP datagrams) or
       as threads of this process. Every node
       writes JSON status lines to stdout; the deliberative node prints its port and token. Stops on
       SIGINT/SIGTERM. If a node process dies the others carry on: the flight node detects the lost
       link within three heartbeats and hovers, then lands.
node   runs one node (what `run` starts in each child process).

config (JSON, see examples/kernel/):
  {"vehicle": "../vehicles/rmax.json", "home": [lat, lon], "speed": 1, "heartbeat_s": 0.1,
   "processes": true, "transport": "tcp", "vision": true, "server": {"port": 0, "token": "T"},
   "node_lost_land_s": 5}
  "vision" may also be {"scene": "scene.json", "camera": {...}, "rate_hz": 5, "geojson": "bodies.geojson"}:
  the vision node then renders, detects and geolocates bodies (docs/KERNEL.md, "Vision node").
)";

std::atomic<bool> g_stop{false};
extern "C" void on_kernel_signal(int) { g_stop = true; }

std::mutex g_out_mu;
void print_line(const std::string& line) {
  std::lock_guard lk(g_out_mu);
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

kernel::KernelConfig load(const Args& args) {
  auto f = args.get("config");
  if (!f) throw UsageError("--config FILE is required");
  try {
    return kernel::load_kernel_config(*f, chart_path("flight_modes.scxml").parent_path());
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

uint16_t free_port(bool udp) {
  int fd = ::socket(AF_INET, udp ? SOCK_DGRAM : SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    throw std::runtime_error("cannot find a free port on 127.0.0.1");
  ::close(fd);
  return ntohs(a.sin_port);
}

uint16_t port_arg(const Args& a, const char* name) {
  double p = a.number(name, 0);
  if (p < 1 || p > 65535) throw UsageError(std::string("--") + name + " must be 1..65535");
  return static_cast<uint16_t>(p);
}

int kernel_node(const Words& words) {
  Args args(words, {"config", "role", "link-port", "vision-port"}, {});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  auto cfg = load(args);
  std::string role = args.get_or("role", "");
  std::signal(SIGINT, on_kernel_signal);
  std::signal(SIGTERM, on_kernel_signal);
  try {
    if (role == "flight") {
      auto listen = [&](const char* port) {
        return cfg.udp ? kernel::link::udp_listen("127.0.0.1", port_arg(args, port))
                       : kernel::link::tcp_listen("127.0.0.1", port_arg(args, port));
      };
      auto dl = listen("link-port");
      std::unique_ptr<kernel::link::Transport> vl;
      if (args.get("vision-port")) vl = listen("vision-port");
      kernel::run_flight_node(cfg, std::move(dl), std::move(vl), g_stop, print_line);
    } else if (role == "deliberative" || role == "vision") {
      const char* port = role == "vision" ? "vision-port" : "link-port";
      auto to_flight = cfg.udp ? kernel::link::udp_connect("127.0.0.1", port_arg(args, port))
                               : kernel::link::tcp_connect("127.0.0.1", port_arg(args, port));
      (role == "vision" ? kernel::run_vision_node : kernel::run_deliberative_node)(cfg, std::move(to_flight), g_stop,
                                                                                  print_line);
    } else {
      throw UsageError("--role must be flight, deliberative or vision");
    }
  } catch (const hcsm::LoadError& e) {
    throw InputError(e.what());
  }
  return kExitOk;
}

int kernel_run(const Words& words) {
  Args args(words, {"config"}, {});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals().front() + "'");
  auto cfg = load(args);
  std::signal(SIGINT, on_kernel_signal);
  std::signal(SIGTERM, on_kernel_signal);
  if (!cfg.processes) {
    auto dv = kernel::link::make_local_pair();
    auto fv = kernel::link::make_local_pair();
    std::vector<std::thread> threads;
    threads.emplace_back([&] {
      kernel::run_flight_node(cfg, std::move(dv.a), cfg.vision ? std::move(fv.a) : nullptr, g_stop, print_line);
    });
    threads.emplace_back([&] { kernel::run_deliberative_node(cfg, std::move(dv.b), g_stop, print_line); });
    if (cfg.vision) threads.emplace_back([&] { kernel::run_vision_node(cfg, std::move(fv.b), g_stop, print_line); });
    for (auto& t : threads) t.join();
    return kExitOk;
  }
  // Separate processes: this one supervises.
  std::string self = "/proc/self/exe";
  std::string cfg_path = *args.get("config");
  std::string link_port = std::to_string(free_port(cfg.udp)), vision_port = std::to_string(free_port(cfg.udp));
  struct Child {
    std::string role;
    pid_t pid = -1;
    bool alive = false;
  };
  std::vector<Child> children;
  auto spawn = [&](const std::string& role, std::vector<std::string> extra) {
    std::vector<std::string> argv_s{"kestrel", "kernel", "node", "--config", cfg_path, "--role", role};
    argv_s.insert(argv_s.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
      throw std::runtime_error("cannot start the " + role + " node process");
    children.push_back({role, pid, true});
  };
  std::vector<std::string> flight_args{"--link-port", link_port};
  if (cfg.vision) flight_args.insert(flight_args.end(), {"--vision-port", vision_port});
  spawn("flight", flight_args);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // let it bind before the others connect (they retry anyway)
  spawn("deliberative", {"--link-port", link_port});
  if (cfg.vision) spawn("vision", {"--vision-port", vision_port});
  std::string pids;
  for (auto& c : children) pids += (pids.empty() ? "" : ",") + std::string("\"") + c.role + "\":" + std::to_string(c.pid);
  print_line("{\"kernel\":\"started\",\"pids\":{" + pids + "}}");
  int alive = static_cast<int>(children.size());
  bool stopping = false;
  while (alive > 0) {
    if (g_stop && !stopping) {
      stopping = true;
      for (auto& c : children)
        if (c.alive) ::kill(c.pid, SIGTERM);
    }
    int status = 0;
    pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (auto& c : children)
        if (c.pid == pid && c.alive) {
          c.alive = false;
          --alive;
          std::string how = WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                                : "status " + std::to_string(WEXITSTATUS(status));
          print_line("{\"kernel\":\"node_exited\",\"node\":\"" + c.role + "\",\"how\":\"" + how + "\"}");
        }
      continue;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return kExitOk;
}

}  // namespace

int cmd_kernel(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h") {
    std::fputs(kHelp, words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  Words rest(words.begin() + 1, words.end());
  if (words[0] == "run") return kernel_run(rest);
  if (words[0] == "node") return kernel_node(rest);
  throw UsageError("unknown verb '" + words[0] + "' (expected: run, node)");
}

}  // namespace kestrel::cli
