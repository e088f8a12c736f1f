# The fleet bus (fleet/, docs/FLEET.md). codec: no network. bus: a real mosquitto broker on a free
# loopback port per test (broker.hpp). scenario: ten `kestrel mission run --mqtt` processes on one
# broker that is killed and restarted mid-flight, watched by `kestrel fleet watch`.
kestrel_test(NAME fleet_codec_test SRCS codec_test.cpp DEPS kestrel::fleet)
kestrel_test(NAME fleet_bus_test SRCS bus_test.cpp DEPS kestrel::fleet PkgConfig::MOSQUITTO)
add_test(NAME fleet.scenario_broker_restart
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fleet_scenario_test.py $<TARGET_FILE:kestrel>)
set_tests_properties(fleet.scenario_broker_restart PROPERTIES LABELS "cli;scenario" TIMEOUT 600)
add_test(NAME fleet.lockstep_broker_restart
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fleet_lockstep_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(fleet.lockstep_broker_restart PROPERTIES LABELS "cli;scenario" TIMEOUT 600)
add_test(NAME cli.fleet_options COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fleet_cli_test.py $<TARGET_FILE:kestrel>)
set_tests_properties(cli.fleet_options PROPERTIES LABELS "cli" TIMEOUT 180)
# `kestrel traffic --from-mqtt` on tracks published out of order, twice, malformed: the events equal the
# offline run's on the same file; --until-offline, --count, SIGTERM; events published back.
add_test(NAME cli.fleet_traffic_online
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fleet_traffic_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.fleet_traffic_online PROPERTIES LABELS "cli" TIMEOUT 300)
# The traffic loop across processes: `kestrel mission traffic --mqtt` (two UAVs, a small SUMO scene made
# at test time; exit 77 without SUMO) and `kestrel traffic --from-mqtt` on one broker killed and restarted
# mid-mission: every track once, the online events equal the offline run's, outputs unchanged by the bus.
add_test(NAME fleet.scenario_traffic_online
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/fleet_traffic_scenario_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(fleet.scenario_traffic_online PROPERTIES LABELS "cli;scenario" TIMEOUT 600 SKIP_RETURN_CODE 77)
