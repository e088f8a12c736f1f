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

# mavlink/: SHA-256 of MAVLink v2 message signing (libcrypto only)
find_package(OpenSSL QUIET COMPONENTS Crypto)
kestrel_require(OpenSSL_FOUND "OpenSSL's libcrypto" "libssl-dev")

find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
kestrel_require(OpenCV_FOUND "OpenCV (core, imgproc, imgcodecs)" "libopencv-dev")

# Duktape 2.7 is compiled here from the amalgamated source Debian's duktape-dev ships beside its
# shared library (/usr/share/duktape: duktape.c, duktape.h, duk_config.h), with Debian's configuration
# plus one hook (cmake/duktape/duk_config.h.in) that lets the ECMAScript operation budget stop native
# built-ins such as a backtracking regular expression. The objects go into kestrel_hcsm itself (the
# hook is defined there): nothing else links Duktape, and nothing of it is installed apart.
find_file(DUKTAPE_SOURCE duktape.c PATHS /usr/share/duktape NO_DEFAULT_PATH)
find_file(DUKTAPE_HEADER duktape.h PATHS /usr/share/duktape NO_DEFAULT_PATH)
find_file(DUKTAPE_CONFIG duk_config.h PATHS /usr/share/duktape NO_DEFAULT_PATH)
if(DUKTAPE_SOURCE AND DUKTAPE_HEADER AND DUKTAPE_CONFIG)
  file(STRINGS ${DUKTAPE_SOURCE} _kestrel_duk_hook REGEX "^DUK_INTERNAL void duk_native_stack_check\\(duk_hthread \\*thr\\) {$")
  if(NOT _kestrel_duk_hook)
    message(FATAL_ERROR "${DUKTAPE_SOURCE}: duk_native_stack_check(duk_hthread *thr) not found; "
                        "cmake/duktape/duk_config.h.in's budget hook is written for Duktape 2.7")
  endif()
  set(DUKTAPE_FOUND TRUE)
  set(KESTREL_DUKTAPE_DIR ${CMAKE_BINARY_DIR}/duktape)
  configure_file(${DUKTAPE_SOURCE} ${KESTREL_DUKTAPE_DIR}/duktape.c COPYONLY)
  configure_file(${DUKTAPE_HEADER} ${KESTREL_DUKTAPE_DIR}/duktape.h COPYONLY)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/duktape/duk_config.h.in ${KESTREL_DUKTAPE_DIR}/duk_config.h @ONLY)
  add_library(kestrel_duktape OBJECT ${KESTREL_DUKTAPE_DIR}/duktape.c)
  set_target_properties(kestrel_duktape PROPERTIES POSITION_INDEPENDENT_CODE ON C_STANDARD 99)
  # Third-party code as Debian builds it: optimised in every build type, no warnings, and not
  # instrumented by the sanitizer build (it was an uninstrumented shared library before).
  target_compile_options(kestrel_duktape PRIVATE -O2 -w -fno-sanitize=all)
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
