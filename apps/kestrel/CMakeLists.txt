# The `kestrel` executable: one cmd_<area>.cpp per CLI area, linking the modules it fronts. Charts
# and examples are found at run time from the binary (<prefix>/share/kestrel when installed), with
# the source tree as the fallback of a build tree (cli.hpp: share_dir()).
file(GLOB KESTREL_CLI_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_subdirectory(station)
add_executable(kestrel ${KESTREL_CLI_SRCS})
target_link_libraries(kestrel PRIVATE kestrel::core kestrel::hcsm kestrel::gis kestrel::gis_ogr kestrel::reasoning kestrel::traffic kestrel::kernel
  kestrel::tasks kestrel::vision kestrel_station kestrel::fleet nlohmann_json::nlohmann_json opencv_imgcodecs kestrel_warnings)
target_compile_definitions(kestrel PRIVATE
  KESTREL_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  KESTREL_VERSION="${PROJECT_VERSION}")
install(TARGETS kestrel RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
