kestrel_test(NAME mavlink_codec_test SRCS codec_test.cpp parser_test.cpp DEPS kestrel::mavlink)

# The independent check against node-mavlink (npm, tests/mavlink/js, installed by scripts/setup.sh):
# codec interop through interop_tool, and a node-mavlink ground station flying a mission on
# `kestrel sim serve --mavlink`. Skipped, saying so, only when node.js is absent.
add_executable(mavlink_interop_tool interop_tool.cpp)
target_link_libraries(mavlink_interop_tool PRIVATE kestrel::mavlink nlohmann_json::nlohmann_json kestrel_warnings)
find_program(KESTREL_NODE node)
foreach(t codec mission)
  if(KESTREL_NODE)
    add_test(NAME mavlink.node_${t}
             COMMAND ${KESTREL_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/js/${t}.test.js
                     --tool $<TARGET_FILE:mavlink_interop_tool> --kestrel $<TARGET_FILE:kestrel>
                     --work ${CMAKE_CURRENT_BINARY_DIR}/node_${t})
  else()
    add_test(NAME mavlink.node_${t} COMMAND ${CMAKE_COMMAND} -E echo "SKIPPED: node.js not found (needed for node-mavlink)")
    set_tests_properties(mavlink.node_${t} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED")
  endif()
  set_tests_properties(mavlink.node_${t} PROPERTIES LABELS unit TIMEOUT 300)
endforeach()

# The MAVLink vehicle backend against `kestrel sim serve --mavlink` in another process (about a minute
# of real time at --speed 10: labelled scenario).
add_test(NAME mavlink.backend_vs_sim
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/backend_test.py $<TARGET_FILE:kestrel> ${CMAKE_CURRENT_BINARY_DIR}/backend)
set_tests_properties(mavlink.backend_vs_sim PROPERTIES LABELS "unit;scenario" TIMEOUT 900)

# Bad usage is exit 2 with the option named (CLI golden tests).
foreach(case
    "sim_key_without_port|--mavlink-key needs --mavlink|sim;serve;--mavlink-key;k"
    "sim_bad_port|--mavlink must be a UDP port|sim;serve;--mavlink;70000"
    "mission_bad_vehicle|--vehicle expects sim or mavlink:udp:HOST:PORT|mission;run;--vehicle;mavlink:tcp:1"
    "mission_vehicle_with_home|without --home, --fault or --landing marker|mission;run;--vehicle;mavlink:udp:127.0.0.1:9;--home;58.4,15.5"
    "mission_sim_speed_alone|--sim-speed goes with --vehicle|mission;run;--area;58.4,15.52,58.401,15.521;--sim-speed;5")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 expect)
  list(SUBLIST parts 2 -1 argv)
  # $0: kestrel, $1: the message expected on stderr, then the arguments
  add_test(NAME mavlink.cli_${name}
           COMMAND /bin/sh -c "k=\"$0\" e=\"$1\"; shift; out=$(\"$k\" \"$@\" 2>&1); rc=$?; echo \"$out (exit $rc)\"; [ $rc -eq 2 ] && printf '%s' \"$out\" | grep -qF -- \"$e\""
                   $<TARGET_FILE:kestrel> "${expect}" ${argv})
  set_tests_properties(mavlink.cli_${name} PROPERTIES LABELS unit)
endforeach()
