// The CLI's glue between a flight and the fleet bus (docs/FLEET.md): `--mqtt HOST:PORT [--fleet F]
// [--name V]` on `kestrel mission run`, `kestrel mission traffic`, `kestrel sim serve` and `kestrel traffic`.
// A FleetReporter turns what a run streams — telemetry samples, chart macrosteps, saliency and traffic
// events, tracked positions — into fleet messages on one fleet::Publisher; publishing only queues, so
// the flight never waits for the network. finish() drains, says offline and prints the publisher's figures on stderr as one line
// `kestrel fleet: {...}`.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli.hpp"
#include "kestrel/fleet/publisher.hpp"
#include "kestrel/hcsm/trace.hpp"
#include "kestrel/tasks/mission.hpp"

namespace kestrel::fleet {
struct TrackFix;
}

namespace kestrel::cli {

/// The value options of a publishing command: mqtt, fleet, name.
const std::vector<std::string>& fleet_options();

class FleetReporter {
 public:
  FleetReporter(const fleet::BrokerAddress& broker, const std::string& fleet, const std::string& vehicle);
  ~FleetReporter();
  /// Every sample on the telemetry topic; the state topic (retained) at most once a simulated second.
  void telemetry(const tasks::TelemetrySample& s);
  /// A sink that publishes every macrostep that exited or entered states, then hands it to `next`.
  hcsm::TraceSink* trace(hcsm::TraceSink* next);
  /// A saliency event (vision::SaliencyEvent::json()) at `t_s`.
  void saliency(double t_s, const std::string& json);
  /// A traffic event (traffic/'s event JSON) at `t_s`.
  void event(double t_s, const std::string& json);
  /// A tracked position (fleet/track.hpp) at its own time.
  void track(const fleet::TrackFix& fix);
  /// Publishes the last state, closes the publisher, prints its figures. Idempotent.
  void finish();

 private:
  struct Tee;
  std::string vehicle_;
  fleet::Publisher pub_;
  std::unique_ptr<Tee> tee_;
  std::optional<tasks::TelemetrySample> last_;
  double last_state_t_s_ = -1e300;
  bool finished_ = false;
};

/// A traffic event's time: its "t", else its "end", else 0 (traffic/'s event JSON, docs/TRAFFIC.md).
double event_time_s(const std::string& json);

/// One reporter per vehicle when --mqtt is given: `vehicles` names (valid_name) under --fleet (default
/// "default"); none without --mqtt. Throws UsageError / InputError on bad options.
std::vector<std::unique_ptr<FleetReporter>> fleet_reporters(const Args& args, const std::vector<std::string>& vehicles);

}  // namespace kestrel::cli
