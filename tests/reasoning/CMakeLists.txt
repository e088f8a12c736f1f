# reasoning tests: unit tests (also run under ASan/UBSan in CI), CLI golden tests and a small SUMO
# scenario scored against SUMO's own ground truth.
kestrel_test(NAME reasoning_mtl_test SRCS mtl_test.cpp DEPS kestrel::reasoning)
kestrel_test(NAME reasoning_chronicle_test SRCS chronicle_parser_test.cpp chronicle_engine_test.cpp
  DEPS kestrel::reasoning)
kestrel_test(NAME reasoning_stream_test SRCS stream_test.cpp DEPS kestrel::reasoning)
kestrel_test(NAME reasoning_traffic_test SRCS traffic_test.cpp csv_input_test.cpp traffic_gis_test.cpp
  DEPS kestrel::reasoning)

# CLI golden tests on small fixtures.
set(R ${CMAKE_CURRENT_SOURCE_DIR}/data)
add_test(NAME reasoning_cli_chronicle_check_ok
  COMMAND kestrel chronicle check ${CMAKE_SOURCE_DIR}/examples/chronicles/traffic.chron)
set_tests_properties(reasoning_cli_chronicle_check_ok PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "traffic.chron: ok, 8 chronicles: .*overtake")
add_test(NAME reasoning_cli_chronicle_check_error COMMAND kestrel chronicle check ${R}/bad.chron)
set_tests_properties(reasoning_cli_chronicle_check_error PROPERTIES LABELS cli WILL_FAIL TRUE)
add_test(NAME reasoning_cli_chronicle_check_error_message COMMAND kestrel chronicle check ${R}/bad.chron)
set_tests_properties(reasoning_cli_chronicle_check_error_message PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad.chron:4:9: unknown event 'behnd_end'")
add_test(NAME reasoning_cli_traffic_golden
  COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DDATA=${R} -DOUT=${CMAKE_CURRENT_BINARY_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/traffic_golden.cmake)
set_tests_properties(reasoning_cli_traffic_golden PROPERTIES LABELS cli)
add_test(NAME reasoning_cli_traffic_strict
  COMMAND kestrel traffic --roads ${R}/road.geojson --tracks ${R}/bad_tracks.csv --strict)
set_tests_properties(reasoning_cli_traffic_strict PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad_tracks.csv:3: lat: expected a number")
# Two 1 Hz tracks, the second starting at 30 s: the matcher holds 1 Hz results for 12 fixes (12 s), so
# the reorder bound follows the tracks' rate; with the fixed 5 s bound 7 positions arrived late.
add_test(NAME reasoning_cli_traffic_one_hertz_not_late
  COMMAND kestrel traffic --roads ${R}/road.geojson --tracks ${R}/one_hertz_tracks.csv)
set_tests_properties(reasoning_cli_traffic_one_hertz_not_late PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "\"late\":0,")

# A small SUMO scenario generated at test time (about 20 s), scored against SUMO's ground truth.
find_program(KESTREL_SUMO sumo)
find_package(Python3 COMPONENTS Interpreter)
if(KESTREL_SUMO AND Python3_FOUND)
  add_test(NAME reasoning_sumo_rural_scenario
    COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DPYTHON=${Python3_EXECUTABLE}
            -DSCRIPTS=${CMAKE_SOURCE_DIR}/scripts/traffic -DOUT=${CMAKE_CURRENT_BINARY_DIR}/sumo_rural
            -P ${CMAKE_CURRENT_SOURCE_DIR}/sumo_scenario.cmake)
  set_tests_properties(reasoning_sumo_rural_scenario PROPERTIES LABELS scenario TIMEOUT 300)
  add_test(NAME reasoning_sumo_rural_scenario_track_bias
    COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DPYTHON=${Python3_EXECUTABLE}
            -DSCRIPTS=${CMAKE_SOURCE_DIR}/scripts/traffic -DOUT=${CMAKE_CURRENT_BINARY_DIR}/sumo_rural_track
            -DBIAS_MODEL=track -P ${CMAKE_CURRENT_SOURCE_DIR}/sumo_scenario.cmake)
  set_tests_properties(reasoning_sumo_rural_scenario_track_bias PROPERTIES LABELS scenario TIMEOUT 300)
endif()
