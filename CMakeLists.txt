# Kestrel — an autonomy stack for unmanned aircraft.
# Top level: options, dependencies, then one subdirectory per module. The module graph is a DAG:
#   core <- hcsm, gis, reasoning, mavlink;  gis <- flight <- sim;  reasoning, gis <- traffic;  gis <- vision;
#   flight, sim, hcsm, gis, reasoning, mavlink <- kernel <- tasks;  core <- fleet (the MQTT fleet bus)
# (the kernel never links traffic or vision), and the `kestrel` CLI in apps/ links them all.
# docs/ARCHITECTURE.md draws it; check it with `cmake --graphviz=deps.dot build`.
# `cmake --install build --prefix P` installs the CLI, libraries, headers, charts and the
# find_package(Kestrel) / pkg-config files (cmake/KestrelInstall.cmake, docs/INSTALL.md).
cmake_minimum_required(VERSION 3.25)
project(kestrel VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(KestrelOptions)
include(KestrelDeps)

enable_testing()

add_subdirectory(core)
add_subdirectory(mavlink)
add_subdirectory(hcsm)
add_subdirectory(gis)
add_subdirectory(vision)
add_subdirectory(reasoning)
add_subdirectory(traffic)
add_subdirectory(kernel)
add_subdirectory(tasks)
add_subdirectory(fleet)
add_subdirectory(apps/kestrel)

include(KestrelInstall)  # after every module: installs and exports what kestrel_module() declared

if(KESTREL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(KESTREL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(KESTREL_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
