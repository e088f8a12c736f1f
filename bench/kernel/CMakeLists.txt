kestrel_bench(NAME kernel_bench SRCS kernel_bench.cpp DEPS kestrel::kernel kestrel::hcsm Threads::Threads)
# issue 19: the cost of the heaviest accepted command in the control loop, and the attack tool
kestrel_bench(NAME kernel_flight_loop_hardening_bench SRCS flight_loop_hardening_bench.cpp DEPS kestrel::kernel)
add_executable(kernel_attack_jitter attack_jitter.cpp)
target_link_libraries(kernel_attack_jitter PRIVATE kestrel::kernel GTest::gtest Threads::Threads kestrel_warnings)
target_include_directories(kernel_attack_jitter PRIVATE ${CMAKE_SOURCE_DIR}/tests/kernel)
target_compile_definitions(kernel_attack_jitter PRIVATE KESTREL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# issue 14: the vision node's work per frame (render, detect, geolocate, saliency)
kestrel_bench(NAME kernel_vision_node_bench SRCS vision_node_bench.cpp DEPS kestrel::kernel kestrel::vision)
