# The ground station under load: one lockstep search-and-rescue flight with 0, 1, 5 and 20 WebSocket
# viewers attached (docs/PERFORMANCE.md, docs/STATION.md); and what the fleet bus costs it (bus_bench).
kestrel_bench(NAME station_bench SRCS station_bench.cpp
  DEPS kestrel_station kestrel::tasks Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
kestrel_bench(NAME station_bus_bench SRCS bus_bench.cpp
  DEPS kestrel_station kestrel::fleet nlohmann_json::nlohmann_json)
