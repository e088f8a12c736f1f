# A project outside Kestrel that uses an installed Kestrel through find_package (tests/apps runs it:
# cli.install). It links the module libraries it names and runs a shipped chart from the installed
# share/kestrel/charts against the chart's declared bindings.
cmake_minimum_required(VERSION 3.25)
project(kestrel_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(Kestrel 0.1 REQUIRED COMPONENTS core hcsm gis reasoning kernel tasks)
message(STATUS "Kestrel ${Kestrel_VERSION}: modules ${Kestrel_MODULES}; charts in ${Kestrel_CHART_DIR}")

add_executable(kestrel_consumer consumer.cpp)
target_link_libraries(kestrel_consumer PRIVATE Kestrel::hcsm Kestrel::gis Kestrel::tasks)
target_compile_definitions(kestrel_consumer PRIVATE KESTREL_CHART_DIR="${Kestrel_CHART_DIR}")
