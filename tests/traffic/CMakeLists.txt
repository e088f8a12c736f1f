# traffic tests: the pipeline on synthetic matched positions, the GIS feed, traffic::run, CLI golden tests
# on small fixtures, the tracks CSV policy shared with `gis match`, and small SUMO scenarios scored
# against SUMO's own ground truth.
kestrel_test(NAME traffic_test SRCS pipeline_test.cpp gis_feed_test.cpp run_test.cpp
  DEPS kestrel::traffic nlohmann_json::nlohmann_json)

set(D ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(B ${CMAKE_CURRENT_BINARY_DIR})
add_test(NAME traffic_cli_golden
  COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DDATA=${D} -DOUT=${B}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/traffic_golden.cmake)
set_tests_properties(traffic_cli_golden PROPERTIES LABELS cli)
# A bad row stops the run with file:line:column and exit 2 (--strict, the default, still accepted) ...
add_test(NAME traffic_cli_bad_row
  COMMAND sh -c "$<TARGET_FILE:kestrel> traffic --roads ${D}/road.geojson --tracks ${D}/bad_tracks.csv --strict 2>&1; echo rc=$?")
set_tests_properties(traffic_cli_bad_row PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad_tracks.csv:3:7: lat: expected a finite number, found 'NaN'\nrc=2")
# ... or, with --skip-bad-rows, is reported with its line, left out and counted.
add_test(NAME traffic_cli_skip_bad_rows
  COMMAND sh -c "$<TARGET_FILE:kestrel> traffic --roads ${D}/road.geojson --tracks ${D}/bad_tracks.csv --skip-bad-rows 2>&1; echo rc=$?")
set_tests_properties(traffic_cli_skip_bad_rows PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad_tracks.csv:3:7: lat: expected a finite number, found 'NaN' \\(row skipped\\).*bad_tracks.csv:4:0?.*expected 4 fields as in the header, found 3 \\(row skipped\\).*\"positions\":1,\"skipped_rows\":2,.*rc=0")
# --geojson: the events as a FeatureCollection of Points, the overtake where the overtaker was at its end.
add_test(NAME traffic_cli_geojson
  COMMAND sh -c "rm -f ${B}/events.geojson; $<TARGET_FILE:kestrel> traffic --roads ${D}/road.geojson --tracks ${D}/overtake_tracks.csv --geojson ${B}/events.geojson > /dev/null 2>&1 && cat ${B}/events.geojson")
set_tests_properties(traffic_cli_geojson PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "^\\{\"type\":\"FeatureCollection\",\"features\":\\[\\{\"type\":\"Feature\",\"geometry\":\\{\"type\":\"Point\",\"coordinates\":\\[15\\.62596[0-9]*,58\\.41082[0-9]*\\]\\},\"properties\":\\{\"type\":\"overtake\",\"t_start\":8\\.65,")
# Two 1 Hz tracks, the second starting at 30 s: the matcher holds 1 Hz results for 12 fixes (12 s), so
# the reorder bound follows the tracks' rate; with the fixed 5 s bound 7 positions arrived late.
add_test(NAME traffic_cli_one_hertz_not_late
  COMMAND kestrel traffic --roads ${D}/road.geojson --tracks ${D}/one_hertz_tracks.csv)
set_tests_properties(traffic_cli_one_hertz_not_late PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "\"late\":0,")
# The tracks CSV: one reader for `gis match` and `traffic` (same error for the same bad file), a
# byte-order mark, times and coordinates out of range, a 10-million-column header, and no events file
# left looking complete by a failed or killed run.
add_test(NAME traffic_cli_tracks_csv
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tracks_csv_cli_test.sh $<TARGET_FILE:kestrel> ${D} ${B}/tracks_csv)
set_tests_properties(traffic_cli_tracks_csv PROPERTIES LABELS cli TIMEOUT 120)

# A small SUMO scenario generated at test time (about 20 s), scored against SUMO's ground truth.
find_program(KESTREL_SUMO sumo)
find_package(Python3 COMPONENTS Interpreter)
if(KESTREL_SUMO AND Python3_FOUND)
  add_test(NAME traffic_sumo_rural_scenario
    COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DPYTHON=${Python3_EXECUTABLE}
            -DSCRIPTS=${CMAKE_SOURCE_DIR}/scripts/traffic -DOUT=${B}/sumo_rural
            -P ${CMAKE_CURRENT_SOURCE_DIR}/sumo_scenario.cmake)
  set_tests_properties(traffic_sumo_rural_scenario PROPERTIES LABELS scenario TIMEOUT 300)
  add_test(NAME traffic_sumo_rural_scenario_track_bias
    COMMAND ${CMAKE_COMMAND} -DKESTREL=$<TARGET_FILE:kestrel> -DPYTHON=${Python3_EXECUTABLE}
            -DSCRIPTS=${CMAKE_SOURCE_DIR}/scripts/traffic -DOUT=${B}/sumo_rural_track
            -DBIAS_MODEL=track -P ${CMAKE_CURRENT_SOURCE_DIR}/sumo_scenario.cmake)
  set_tests_properties(traffic_sumo_rural_scenario_track_bias PROPERTIES LABELS scenario TIMEOUT 300)
endif()

# scripts/traffic/score_mission.py --switches (the whole loop's identity-switch diagnostic) on a made-up run.
add_test(NAME traffic_score_mission_switches COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/score_mission_switches_test.py ${CMAKE_SOURCE_DIR})
set_tests_properties(traffic_score_mission_switches PROPERTIES LABELS "unit")
