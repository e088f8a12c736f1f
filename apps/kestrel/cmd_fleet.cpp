// kestrel fleet watch: subscribe to the fleet bus (docs/FLEET.md) and print every message as one JSON
// line; malformed messages are reported on stderr and counted, never fatal.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <mutex>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/fleet/subscriber.hpp"

namespace kestrel::cli {

namespace {

constexpr const char* kHelp = R"(usage: kestrel fleet watch --broker HOST:PORT [--fleet F] [--count N] [--client-id ID]

Subscribes to the fleet bus (docs/FLEET.md: kestrel/v1/<fleet>/<vehicle>/<kind>) and prints one JSON
line per message: {"topic","kind","fleet","vehicle","session","seq","t_s","retained","data"}.
Transitions, saliency and traffic events are printed once each (deduplicated by session and
sequence number), however often the broker delivers them. A malformed message is reported on
stderr ("kestrel fleet: malformed: ...") and skipped. Reconnects by itself when the broker goes away.
Stops on SIGINT/SIGTERM, or after --count N messages; then prints its figures on stderr.

options:
  --broker HOST:PORT  the MQTT broker (mosquitto)
  --fleet F           one fleet (default: + = every fleet)
  --count N           stop after N messages
  --client-id ID      a persistent session: the broker keeps QoS >= 1 messages for it while away
)";

std::atomic<bool> g_stop{false};
extern "C" void on_fleet_signal(int) { g_stop = true; }

std::string line_of(const std::string& topic, const fleet::Message& m) {
  nlohmann::ordered_json j;
  j["topic"] = topic;
  j["kind"] = fleet::kind_name(m.kind);
  j["fleet"] = m.fleet;
  j["vehicle"] = m.vehicle;
  j["session"] = m.session;
  j["seq"] = m.seq;
  j["t_s"] = m.t_s;
  j["retained"] = m.retained;
  j["data"] = nlohmann::ordered_json::parse(m.data);  // decode() made it valid JSON
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

int fleet_watch(const Words& words) {
  Args args(words, {"broker", "fleet", "count", "client-id"}, {});
  if (args.help()) {
    std::fputs(kHelp, stdout);
    return kExitOk;
  }
  if (!args.positionals().empty()) throw UsageError("unexpected argument '" + args.positionals().front() + "'");
  const auto broker = args.get("broker");
  if (!broker) throw UsageError("--broker HOST:PORT is required");
  fleet::SubscriberOptions o;
  o.broker = fleet::parse_broker(*broker, "--broker");
  o.fleet = args.get_or("fleet", "+");
  if (o.fleet != "+" && !fleet::valid_name(o.fleet)) throw UsageError("--fleet expects 1-64 of [A-Za-z0-9_.-] or +");
  o.client_id = args.get_or("client-id", "");
  if (!o.client_id.empty() && !fleet::valid_name(o.client_id)) throw UsageError("--client-id expects 1-64 of [A-Za-z0-9_.-]");
  const double count = args.number("count", 0);
  if (count < 0 || count != static_cast<double>(static_cast<long long>(count))) throw UsageError("--count must be a whole number >= 0");
  std::mutex out;
  std::atomic<long long> printed{0};
  fleet::SubscriberCallbacks cb;
  cb.message = [&](const fleet::Message& m) {
    if (count > 0 && printed >= count) return;
    const std::string line =
        line_of(fleet::topic_string({m.fleet, m.vehicle, m.kind}), m);
    std::lock_guard lock(out);
    std::fwrite(line.data(), 1, line.size(), stdout);
    std::fputc('\n', stdout);
    std::fflush(stdout);
    if (++printed >= count && count > 0) g_stop = true;
  };
  cb.malformed = [&](const fleet::PayloadError& e) {
    std::lock_guard lock(out);
    std::fprintf(stderr, "kestrel fleet: malformed: %s\n", e.what());
  };
  cb.connection = [&](bool up) {
    std::lock_guard lock(out);
    std::fprintf(stderr, "kestrel fleet: %s %s\n", up ? "connected to" : "lost", broker->c_str());
  };
  std::signal(SIGINT, on_fleet_signal);
  std::signal(SIGTERM, on_fleet_signal);
  fleet::Subscriber sub(o, cb);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  sub.stop();
  const auto st = sub.stats();
  std::fprintf(stderr,
               "kestrel fleet: {\"received\":%llu,\"printed\":%lld,\"duplicates\":%llu,\"malformed\":%llu,\"connects\":%llu}\n",
               static_cast<unsigned long long>(st.received), printed.load(), static_cast<unsigned long long>(st.duplicates),
               static_cast<unsigned long long>(st.malformed), static_cast<unsigned long long>(st.connects));
  return kExitOk;
}

}  // namespace

int cmd_fleet(const Words& words) {
  if (words.empty() || words[0] == "--help" || words[0] == "-h") {
    std::fputs(kHelp, words.empty() ? stderr : stdout);
    return words.empty() ? kExitBadInput : kExitOk;
  }
  if (words[0] != "watch") throw UsageError("unknown verb '" + words[0] + "' (expected: watch)");
  return fleet_watch(Words(words.begin() + 1, words.end()));
}

}  // namespace kestrel::cli
