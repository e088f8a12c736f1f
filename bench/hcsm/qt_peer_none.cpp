// Built when Qt 6 SCXML is not installed: no peer.
#include "peer.hpp"

namespace kestrel::hcsm::bench {
void init_qt(int&, char**) {}
void shutdown_qt() {}
std::unique_ptr<Peer> make_qt_peer(const std::string&) { return nullptr; }
const char* qt_version() { return nullptr; }
}  // namespace kestrel::hcsm::bench
