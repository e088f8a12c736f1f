# One folder per module, mirroring the source tree. Every *_test.cpp is registered with ctest through
# gtest_discover_tests and labelled `unit`; scenario and CLI tests carry their own labels.
set(KESTREL_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "The project's shared test data")

# kestrel_test(NAME <name> SRCS <files...> DEPS <targets...> [LABELS ...])
function(kestrel_test)
  cmake_parse_arguments(T "" "NAME" "SRCS;DEPS;LABELS" ${ARGN})
  add_executable(${T_NAME} ${T_SRCS})
  target_link_libraries(${T_NAME} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main kestrel_warnings)
  target_compile_definitions(${T_NAME} PRIVATE
    KESTREL_SOURCE_DIR="${CMAKE_SOURCE_DIR}" KESTREL_SHARED_DATA="${KESTREL_SHARED_DATA}"
    KESTREL_BINARY_DIR="${CMAKE_BINARY_DIR}")
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  # gtest_discover_tests(PROPERTIES LABELS "a;b") keeps only "a" (CMake 3.25 splits the list when it
  # writes the discovery script), so the labels are set by an include file run after discovery.
  gtest_discover_tests(${T_NAME} TEST_LIST ${T_NAME}_TESTS DISCOVERY_TIMEOUT 60)
  set(labels_file "${CMAKE_CURRENT_BINARY_DIR}/${T_NAME}_labels.cmake")
  file(WRITE "${labels_file}"
    "foreach(name IN LISTS ${T_NAME}_TESTS)\n"
    "  set_tests_properties(\"\${name}\" PROPERTIES LABELS \"${T_LABELS}\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${labels_file}")
endfunction()

foreach(dir core hcsm gis reasoning traffic vision kernel tasks apps station fleet mavlink)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
