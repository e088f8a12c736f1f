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
