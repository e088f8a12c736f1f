# Copies the kernel's sources, adds `#include "kestrel/kernel/sim/rigid_body.hpp"` to the EKF's header in
# the copy, and runs the flight-stack include check on it: the check must fail and name that file.
file(REMOVE_RECURSE ${WORK_DIR})
file(COPY ${SOURCE_DIR}/kernel/include ${SOURCE_DIR}/kernel/src ${SOURCE_DIR}/kernel/flight_stack_includes.cmake
     DESTINATION ${WORK_DIR}/kernel)
set(ekf ${WORK_DIR}/kernel/include/kestrel/kernel/estimation/ekf.hpp)
file(READ ${ekf} text)
file(WRITE ${ekf} "#include \"kestrel/kernel/sim/rigid_body.hpp\"\n${text}")
execute_process(COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${WORK_DIR}/kernel -P ${WORK_DIR}/kernel/flight_stack_includes.cmake
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the include check passed a flight stack that includes the simulator")
endif()
if(NOT err MATCHES "estimation/ekf.hpp")
  message(FATAL_ERROR "the include check failed without naming the file: ${err}")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
