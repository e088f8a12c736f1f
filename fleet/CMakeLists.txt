# fleet: the MQTT fleet bus (docs/FLEET.md) — topics and their QoS, the versioned JSON payloads and
# their decoder, a publisher that never blocks its caller (a bounded queue drained by its own network
# thread, reconnecting with backoff) and a subscriber with callbacks and exactly-once dedup. Depends on
# core (InputError) and libmosquitto (Debian libmosquitto-dev); knows nothing of missions or vehicles.
pkg_check_modules(MOSQUITTO QUIET IMPORTED_TARGET GLOBAL libmosquitto)
kestrel_require(MOSQUITTO_FOUND "libmosquitto (MQTT client)" "libmosquitto-dev")

kestrel_module(NAME fleet
  SRCS src/topics.cpp src/message.cpp src/connection.cpp src/publisher.cpp src/subscriber.cpp src/track.cpp
  DEPS kestrel::core
  PRIVATE_DEPS nlohmann_json::nlohmann_json PkgConfig::MOSQUITTO Threads::Threads)
