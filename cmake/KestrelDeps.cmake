# Third-party dependencies, all from Debian 12 packages. A missing one stops the configure step with
# the name of the package that provides it (scripts/setup.sh installs them all).
function(kestrel_require found what package)
  if(NOT ${found})
    message(FATAL_ERROR "Kestrel needs ${what}: install the Debian package '${package}' "
                        "(apt-get install ${package}, or run scripts/setup.sh)")
  endif()
endfunction()

find_package(PkgConfig QUIET)
kestrel_require(PKG_CONFIG_FOUND "pkg-config" "pkg-config")

find_package(Threads REQUIRED)

find_package(Eigen3 3.4 QUIET NO_MODULE)
kestrel_require(Eigen3_FOUND "Eigen 3.4" "libeigen3-dev")

list(APPEND CMAKE_MODULE_PATH /usr/share/cmake/geographiclib)
find_package(GeographicLib QUIET)
kestrel_require(GeographicLib_FOUND "GeographicLib" "libgeographiclib-dev")

find_package(Boost 1.74 QUIET)
kestrel_require(Boost_FOUND "Boost (Asio, Beast)" "libboost-dev")

find_package(SQLite3 QUIET)
kestrel_require(SQLite3_FOUND "SQLite 3" "libsqlite3-dev")

find_package(pugixml QUIET)
kestrel_require(pugixml_FOUND "pugixml" "libpugixml-dev")

find_package(nlohmann_json 3.10 QUIET)
kestrel_require(nlohmann_json_FOUND "nlohmann-json" "nlohmann-json3-dev")

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
kestrel_require(OpenCV_FOUND "OpenCV (core, imgproc, imgcodecs)" "libopencv-dev")

find_path(DUKTAPE_INCLUDE_DIR duktape.h)
find_library(DUKTAPE_LIBRARY NAMES duktape)
if(DUKTAPE_INCLUDE_DIR AND DUKTAPE_LIBRARY)
  set(DUKTAPE_FOUND TRUE)
  add_library(kestrel_duktape INTERFACE)
  target_include_directories(kestrel_duktape SYSTEM INTERFACE ${DUKTAPE_INCLUDE_DIR})
  target_link_libraries(kestrel_duktape INTERFACE ${DUKTAPE_LIBRARY} m)
  add_library(Duktape::duktape ALIAS kestrel_duktape)
endif()
kestrel_require(DUKTAPE_FOUND "Duktape 2.7" "duktape-dev")

if(KESTREL_BUILD_TESTS)
  find_package(GTest QUIET)
  kestrel_require(GTest_FOUND "GoogleTest" "libgtest-dev")
  include(GoogleTest)
endif()
if(KESTREL_BUILD_BENCH)
  find_package(benchmark QUIET)
  kestrel_require(benchmark_FOUND "Google Benchmark" "libbenchmark-dev")
endif()
