# Google Benchmark programs, one folder per module (bench/<module>/CMakeLists.txt).
# Run them from a Release or RelWithDebInfo build; docs/PERFORMANCE.md records the commands and figures.
function(kestrel_bench)
  cmake_parse_arguments(B "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${B_NAME} ${B_SRCS})
  target_link_libraries(${B_NAME} PRIVATE ${B_DEPS} benchmark::benchmark kestrel_warnings)
  target_compile_definitions(${B_NAME} PRIVATE
    KESTREL_SOURCE_DIR="${CMAKE_SOURCE_DIR}" KESTREL_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
endfunction()

foreach(dir hcsm gis vision reasoning traffic kernel tasks station fleet mavlink)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
