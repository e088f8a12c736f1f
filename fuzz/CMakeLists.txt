# libFuzzer targets (configure with CC=clang CXX=clang++ -DKESTREL_BUILD_FUZZ=ON), one folder per module.
# `cmake --build DIR --target fuzzers` builds them all (and only what they need); every fuzzer given a
# short run below is a ctest with label `fuzz` (`ctest -L fuzz`), which `scripts/quickstart test` runs.
set(KESTREL_FUZZ_SECONDS 20 CACHE STRING "Length of each fuzzer's short run (ctest -L fuzz), in seconds")
add_custom_target(fuzzers)

function(kestrel_fuzzer)
  cmake_parse_arguments(F "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${F_NAME} ${F_SRCS})
  target_compile_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${F_NAME} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${F_NAME} PRIVATE ${F_DEPS})
  add_dependencies(fuzzers ${F_NAME})
endfunction()

# kestrel_fuzz_short(<fuzzer> <seed dir relative to the source tree>...): a short run as a ctest. New
# inputs go to a folder in the build tree; the committed seed folders are only read. Crashes leave their
# input in the build folder (artifact prefix) and fail the test. A fixed -seed makes CI runs repeat the
# same exploration (up to the time cut); long runs with fresh seeds are in the module docs.
function(kestrel_fuzz_short fuzzer)
  set(seeds)
  foreach(d ${ARGN})
    list(APPEND seeds ${CMAKE_SOURCE_DIR}/${d})
  endforeach()
  set(work ${CMAKE_CURRENT_BINARY_DIR}/short/${fuzzer})
  file(MAKE_DIRECTORY ${work}/corpus)
  add_test(NAME fuzz.${fuzzer}
           COMMAND $<TARGET_FILE:${fuzzer}> -seed=1 -max_total_time=${KESTREL_FUZZ_SECONDS} -max_len=4096 -timeout=10
                   -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=${work}/
                   ${work}/corpus ${seeds})
  set_tests_properties(fuzz.${fuzzer} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

foreach(dir hcsm gis vision reasoning kernel tasks station fleet mavlink)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# Short runs of the fuzzers whose folders do not register their own (hcsm's do: hcsm_fuzz_*_short).
kestrel_fuzz_short(gis_geojson_fuzzer fuzz/gis/corpus/geojson)
kestrel_fuzz_short(gis_tracks_csv_fuzzer fuzz/gis/corpus/csv)
kestrel_fuzz_short(kernel_protocol_fuzzer fuzz/kernel/corpus_protocol)
kestrel_fuzz_short(kernel_frame_fuzzer fuzz/kernel/corpus_frame)
kestrel_fuzz_short(mavlink_parser_fuzzer fuzz/mavlink/corpus)
kestrel_fuzz_short(reasoning_chronicle_fuzzer examples/chronicles tests/reasoning/data)
kestrel_fuzz_short(reasoning_mtl_fuzzer tests/reasoning/data)
kestrel_fuzz_short(vision_image_fuzzer fuzz/vision/corpus)
kestrel_fuzz_short(vision_camera_fuzzer tests/vision/data)
kestrel_fuzz_short(gis_osm_fuzzer tests/gis/data)
kestrel_fuzz_short(gis_grid_fuzzer tests/gis/data)
kestrel_fuzz_short(tasks_plan_fuzzer tests/tasks/data)
kestrel_fuzz_short(vision_marker_map_fuzzer fuzz/vision/corpus_marker_map)
kestrel_fuzz_short(vision_fcd_fuzzer fuzz/vision/corpus_fcd)
kestrel_fuzz_short(station_telemetry_csv_fuzzer fuzz/station/corpus)
kestrel_fuzz_short(station_bus_fuzzer fuzz/station/corpus_bus fuzz/fleet/corpus)
kestrel_fuzz_short(fleet_payload_fuzzer fuzz/fleet/corpus)
