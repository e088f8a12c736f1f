# The ground station under load: one lockstep search-and-rescue flight with 0, 1, 5 and 20 WebSocket
# viewers attached (docs/PERFORMANCE.md, docs/STATION.md).
kestrel_bench(NAME station_bench SRCS station_bench.cpp
  DEPS kestrel_station kestrel::tasks Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
