# The web ground station (kestrel station, docs/STATION.md): a library so the tests and the benchmark
# drive the same server the CLI runs. Boost.Beast stays inside server.cpp. The page (web/) is
# installed to share/kestrel/station, where the CLI finds it beside its binary (cli.hpp: share_dir()).
add_library(kestrel_station STATIC outbox.cpp station.cpp flight.cpp replay.cpp server.cpp bus.cpp)
target_include_directories(kestrel_station PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kestrel_station PUBLIC kestrel::core kestrel::tasks nlohmann_json::nlohmann_json
  PRIVATE kestrel::gis kestrel::fleet Boost::headers Threads::Threads kestrel_warnings)
install(FILES web/index.html web/station.js web/fleet.js web/station.css DESTINATION ${CMAKE_INSTALL_DATADIR}/kestrel/station)
