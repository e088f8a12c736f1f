# The flight software stands on neutral types only: no file of the flight stack (io/, estimation/,
# control/, control_modes, vehicle, airframe, flight_stack) or of the flight node (flight_node*,
# flight_node/, home_frame, monitor_rule) includes a simulator header (kestrel/kernel/sim/...) or a
# host that builds simulated vehicles (sim_server.hpp, nodes.hpp). Included from kernel/CMakeLists.txt
# (checked at configure time) and run as the test kernel.flight_stack_is_sim_free (cmake -P, with
# KERNEL_DIR set; the test also runs it on a copy with a bad include and expects it to fail).
if(NOT KERNEL_DIR)
  set(KERNEL_DIR ${CMAKE_CURRENT_LIST_DIR})
endif()
file(GLOB_RECURSE _flight_files
  ${KERNEL_DIR}/include/kestrel/kernel/io/* ${KERNEL_DIR}/src/io/*
  ${KERNEL_DIR}/include/kestrel/kernel/estimation/* ${KERNEL_DIR}/src/estimation/*
  ${KERNEL_DIR}/include/kestrel/kernel/control/* ${KERNEL_DIR}/src/control/*
  ${KERNEL_DIR}/src/flight_node/*)
list(APPEND _flight_files
  ${KERNEL_DIR}/include/kestrel/kernel/control_modes.hpp ${KERNEL_DIR}/src/control_modes.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/vehicle.hpp ${KERNEL_DIR}/include/kestrel/kernel/airframe.hpp
  ${KERNEL_DIR}/include/kestrel/kernel/flight_stack.hpp ${KERNEL_DIR}/src/flight_stack.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/vision_flight_stack.hpp ${KERNEL_DIR}/src/vision_flight_stack.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/marker_landing.hpp ${KERNEL_DIR}/src/marker_landing.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/cooperative.hpp ${KERNEL_DIR}/src/cooperative.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/flight_node.hpp ${KERNEL_DIR}/src/flight_node.cpp
  ${KERNEL_DIR}/include/kestrel/kernel/home_frame.hpp ${KERNEL_DIR}/include/kestrel/kernel/monitor_rule.hpp)
set(_bad "")
foreach(f IN LISTS _flight_files)
  file(STRINGS ${f} _includes REGEX "^[ \t]*#[ \t]*include")
  foreach(line IN LISTS _includes)
    if(line MATCHES "kestrel/kernel/sim/" OR line MATCHES "kestrel/kernel/(sim_server|nodes)\\.hpp")
      string(APPEND _bad "\n  ${f}: ${line}")
    endif()
  endforeach()
endforeach()
list(LENGTH _flight_files _n)
if(_n LESS 20)
  message(FATAL_ERROR "flight_stack_includes.cmake: found only ${_n} flight-stack files under ${KERNEL_DIR}")
endif()
if(_bad)
  message(FATAL_ERROR "the flight stack must not include the simulator (kernel/CMakeLists.txt):${_bad}")
endif()
