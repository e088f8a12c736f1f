// A peer statechart engine driven the same way as Kestrel's interpreter: load a file, start, then
// one event at a time, each processed to completion. make_qt_peer() returns null when the benchmark
// was built without Qt 6 SCXML (qt_peer_none.cpp); qt_peer.cpp drives QScxmlStateMachine::fromFile.
#pragma once

#include <memory>
#include <string>

namespace kestrel::hcsm::bench {

class Peer {
 public:
  virtual ~Peer() = default;
  virtual void send(const char* event) = 0;  // submit and process to completion
  virtual std::string configuration() = 0;  // active atomic states, for a sanity check
};

/// argc/argv for the Qt application object; called once from main.
void init_qt(int& argc, char** argv);
/// Destroys the Qt application object (before main returns: it refers to main's argc).
void shutdown_qt();
std::unique_ptr<Peer> make_qt_peer(const std::string& file);
const char* qt_version();

}  // namespace kestrel::hcsm::bench
