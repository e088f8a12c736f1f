# kernel tests: unit tests of each part, scenarios in virtual time, sockets on 127.0.0.1 port 0.
# The control laws and the simulator link the flight stack and the simulator only, not the kernel.
kestrel_test(NAME kernel_control_modes_test SRCS control_modes_test.cpp DEPS kestrel::sim)
kestrel_test(NAME kernel_sim_test SRCS sim_test.cpp DEPS kestrel::sim)
kestrel_test(NAME kernel_executive_test SRCS executive_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_link_test SRCS link_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_protocol_test SRCS protocol_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_command_server_test SRCS command_server_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_geofence_test SRCS geofence_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_scenario_test SRCS scenario_test.cpp DEPS kestrel::kernel kestrel::hcsm LABELS "unit;scenario")
# CLI tests: `kestrel sim serve` driven over TCP by a separate client process, and `kestrel kernel run`
# with node processes, one of which is killed.
add_test(NAME cli.sim_serve COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/sim_serve_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
add_test(NAME cli.kernel_run COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/kernel_run_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
add_test(NAME cli.kernel_run_udp COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/kernel_run_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR} udp)
set_tests_properties(cli.sim_serve cli.kernel_run cli.kernel_run_udp PROPERTIES LABELS "cli" TIMEOUT 180)
# issue 19: a relayed command in flight when the flight node's process is killed gets "failed".
add_test(NAME cli.kernel_run_hardening
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/kernel_run_hardening_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.kernel_run_hardening PROPERTIES LABELS "cli;hardening" TIMEOUT 120)
# Two simulated UAVs with their own flight nodes and charts on one lockstep executive.
kestrel_test(NAME kernel_multi_vehicle_test SRCS multi_vehicle_test.cpp DEPS kestrel::kernel kestrel::hcsm LABELS "unit;scenario")
# The flight stack includes no simulator header: the check on the tree, and on a copy of the flight
# stack given a bad include (it must fail there, so it can fail at all).
add_test(NAME kernel.flight_stack_is_sim_free
  COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${CMAKE_SOURCE_DIR}/kernel -P ${CMAKE_SOURCE_DIR}/kernel/flight_stack_includes.cmake)
add_test(NAME kernel.flight_stack_check_catches_a_sim_include
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/flight_stack_check
          -P ${CMAKE_CURRENT_SOURCE_DIR}/flight_stack_check_test.cmake)
set_tests_properties(kernel.flight_stack_is_sim_free kernel.flight_stack_check_catches_a_sim_include PROPERTIES LABELS "unit")
# issue 19: the command server and the flight loop under attack (real loopback sockets)
kestrel_test(NAME kernel_sim_server_hardening_test SRCS sim_server_hardening_test.cpp DEPS kestrel::kernel
  LABELS "unit;hardening")
kestrel_test(NAME kernel_flight_loop_hardening_test SRCS flight_loop_hardening_test.cpp DEPS kestrel::kernel
  LABELS "unit;hardening")
# issue 17: vision-aided estimation on marker maps, vision-based landing, cooperative navigation
kestrel_test(NAME kernel_eskf_test SRCS eskf_test.cpp DEPS kestrel::sim)
kestrel_test(NAME kernel_marker_nav_test SRCS marker_nav_test.cpp DEPS kestrel::simcamera)
kestrel_test(NAME kernel_marker_flight_test SRCS marker_flight_test.cpp DEPS kestrel::simcamera LABELS "unit;scenario")
kestrel_test(NAME kernel_marker_landing_test SRCS landing_test.cpp DEPS kestrel::simcamera LABELS "unit;scenario")
kestrel_test(NAME kernel_coop_test SRCS coop_test.cpp DEPS kestrel::simcamera LABELS "unit;scenario")
add_test(NAME cli.mission_landing_marker COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mission_landing_cli_test.py $<TARGET_FILE:kestrel>)
set_tests_properties(cli.mission_landing_marker PROPERTIES LABELS "cli;scenario" TIMEOUT 600)
# issue 14: the kernel's vision node hosting the vision services (config, the services, three nodes
# as threads over in-memory links flown over a small scene), and `kernel run` with node processes.
kestrel_test(NAME kernel_vision_node_test SRCS vision_node_test.cpp DEPS kestrel::kernel kestrel::vision)
add_test(NAME cli.kernel_run_vision
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/kernel_run_vision_cli_test.py $<TARGET_FILE:kestrel> ${CMAKE_SOURCE_DIR})
set_tests_properties(cli.kernel_run_vision PROPERTIES LABELS "cli" TIMEOUT 180)
