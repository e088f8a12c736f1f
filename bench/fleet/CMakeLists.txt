# The fleet bus through a real mosquitto broker (the tests' broker helper, tests/fleet/broker.hpp).
kestrel_bench(NAME fleet_bench SRCS fleet_bench.cpp DEPS kestrel::fleet Threads::Threads)
target_include_directories(fleet_bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/fleet)
