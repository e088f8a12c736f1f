# Installation: `cmake --install build [--prefix P]` puts, in GNUInstallDirs places,
#   bin/kestrel                                   the CLI
#   include/kestrel/<module>/                     public headers of every module
#   lib/libkestrel_<module>.a                     the module libraries
#   lib/cmake/Kestrel/                            find_package(Kestrel): Kestrel::<module> targets
#   lib/pkgconfig/kestrel.pc                      pkg-config (static libraries: use --static)
#   share/kestrel/charts/                         the shipped charts and their bindings files
#   share/kestrel/examples/                       vehicle parameters, kernel configurations, chronicles
#   share/kestrel/models/                         the learned detector's model (vision/CMakeLists.txt)
# The CLI finds share/kestrel from its own location (apps/kestrel/cli.hpp: share_dir()), so an
# installed tree can be moved as a whole. Modules declared with kestrel_module() are installed and
# exported by it; this file only adds what is common to all of them. Included after every module.
include(CMakePackageConfigHelpers)

set(KESTREL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/Kestrel)
get_property(KESTREL_MODULES GLOBAL PROPERTY KESTREL_MODULES)

# Duktape needs nothing here: its objects are inside libkestrel_hcsm.a (cmake/KestrelDeps.cmake).
install(EXPORT KestrelTargets NAMESPACE Kestrel:: DESTINATION ${KESTREL_CMAKE_DIR})
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/KestrelConfig.cmake.in
  ${CMAKE_BINARY_DIR}/KestrelConfig.cmake INSTALL_DESTINATION ${KESTREL_CMAKE_DIR}
  PATH_VARS CMAKE_INSTALL_DATADIR)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/KestrelConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/KestrelConfig.cmake ${CMAKE_BINARY_DIR}/KestrelConfigVersion.cmake
  DESTINATION ${KESTREL_CMAKE_DIR})

# pkg-config: the libraries in link order (a module after every module that depends on it; modules
# are declared in dependency order, so the reverse of that order).
set(KESTREL_PC_LIBS "")
foreach(m IN LISTS KESTREL_MODULES)
  set(KESTREL_PC_LIBS "-lkestrel_${m} ${KESTREL_PC_LIBS}")
endforeach()
string(STRIP "${KESTREL_PC_LIBS}" KESTREL_PC_LIBS)
file(RELATIVE_PATH KESTREL_PC_PREFIX_REL /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)  # ../.. for lib
string(REGEX REPLACE "/$" "" KESTREL_PC_PREFIX_REL "${KESTREL_PC_PREFIX_REL}")
configure_file(${CMAKE_CURRENT_LIST_DIR}/kestrel.pc.in ${CMAKE_BINARY_DIR}/kestrel.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/kestrel.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# Shared files: every chart folder of a module (<module>/charts/) flat in share/kestrel/charts.
set(KESTREL_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/kestrel)
file(GLOB KESTREL_CHART_FOLDERS LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/*/charts)
foreach(dir IN LISTS KESTREL_CHART_FOLDERS)
  install(DIRECTORY ${dir}/ DESTINATION ${KESTREL_SHARE_DIR}/charts
    FILES_MATCHING PATTERN "*.scxml" PATTERN "*.bindings.json")
endforeach()
install(DIRECTORY ${CMAKE_SOURCE_DIR}/examples/ DESTINATION ${KESTREL_SHARE_DIR}/examples)
install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
