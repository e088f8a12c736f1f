# The web ground station (apps/kestrel/station): HTTP and WebSocket over real loopback sockets, the
# run-folder replay, whole flights through the station (scenario), and (browser/) the page in
# headless Chromium driven by puppeteer-core; the fleet bus as a second source (a real broker).
kestrel_test(NAME station_test SRCS http_test.cpp ws_test.cpp replay_test.cpp
  DEPS kestrel_station kestrel::core Boost::headers nlohmann_json::nlohmann_json Threads::Threads)
kestrel_test(NAME station_flight_test SRCS flight_test.cpp
  DEPS kestrel_station kestrel::core Boost::headers nlohmann_json::nlohmann_json Threads::Threads LABELS "unit;scenario")
# The station on the fleet bus (bus_test.cpp): a real mosquitto per test (tests/fleet/broker.hpp).
kestrel_test(NAME station_bus_test SRCS bus_test.cpp
  DEPS kestrel_station kestrel::fleet kestrel::core Boost::headers nlohmann_json::nlohmann_json PkgConfig::MOSQUITTO Threads::Threads)
target_include_directories(station_bus_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fleet)

# The page in a real browser (browser/station_browser_test.mjs): about 20-30 s, so `scenario`. Its
# npm packages come from scripts/setup.sh (npm ci). Skipped, saying so, only when node is absent;
# without Chromium or puppeteer-core it fails. Screenshots go to the build tree (docs/STATION.md
# says how the committed docs/img/station_*.png were made).
find_program(KESTREL_NODE node)
if(KESTREL_NODE)
  add_test(NAME station_browser
           COMMAND ${KESTREL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/station_browser_test.mjs $<TARGET_FILE:kestrel>
                   ${CMAKE_CURRENT_BINARY_DIR}/browser ${CMAKE_CURRENT_BINARY_DIR}/browser
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/browser)
  # The fleet bus on the page: a broker from tests/fleet/fleet_harness.py, then the node scenario.
  add_test(NAME station_fleet_browser
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/browser/station_fleet_browser_test.py ${KESTREL_NODE}
                   $<TARGET_FILE:kestrel> ${CMAKE_CURRENT_BINARY_DIR}/browser ${CMAKE_CURRENT_BINARY_DIR}/browser_fleet ${CMAKE_SOURCE_DIR})
else()
  foreach(t station_browser station_fleet_browser)
    add_test(NAME ${t} COMMAND sh -c "echo 'SKIPPED: node not found (scripts/setup.sh installs nodejs)'; exit 77")
    set_tests_properties(${t} PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()
set_tests_properties(station_browser station_fleet_browser PROPERTIES LABELS "scenario" TIMEOUT 300)
