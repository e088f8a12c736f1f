# The `kestrel` executable: one cmd_<area>.cpp per CLI area, linking the modules it fronts.
file(GLOB KESTREL_CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(kestrel ${KESTREL_CLI_SRCS})
target_link_libraries(kestrel PRIVATE kestrel::core kestrel::hcsm kestrel::gis kestrel::reasoning kestrel::kernel
  kestrel::tasks kestrel::vision nlohmann_json::nlohmann_json kestrel_warnings)
target_compile_definitions(kestrel PRIVATE KESTREL_CHART_DIR="${CMAKE_SOURCE_DIR}/kernel/charts")
