# The fleet bus (fleet/, docs/FLEET.md). codec: no network. bus: a real mosquitto broker on a free
# loopback port per test (broker.hpp). scenario: ten `kestrel mission run --mqtt` processes on one
# broker that is killed and restarted mid-flight, watched by `kestrel fleet watch`.
kestrel_test(NAME fleet_codec_test SRCS codec_test.cpp DEPS kestrel::fleet)
kestrel_test(NAME fleet_bus_test SRCS bus_test.cpp DEPS kestrel::fleet PkgConfig::MOSQUITTO)
