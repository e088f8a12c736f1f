# kernel: three libraries, so that the flight software cannot lean on the simulator.
#  - kestrel::flight  the flight stack: neutral I/O types (io/), the Vehicle and Airframe interfaces,
#                     the EKF, the flight controller, paths and control laws, FlightStack. Links no
#                     simulator; flight_stack_includes.cmake (run at configure time, before each
#                     archive of this library and of the kernel, and as the test
#                     kernel.flight_stack_is_sim_free) refuses any include of a simulator header in it
#                     or in the flight node.
#  - kestrel::sim     the simulator: rigid body, sensors, vehicle files, the simulated airframe and
#                     UAV, the point mass. Depends on the flight stack's types, never the other way.
#  - kestrel::kernel  the rest: executive and clocks, the flight node running charts, failsafes, links,
#                     the command server, the nodes and `sim serve` (which put simulated UAVs behind
#                     flight nodes); the vision node hosts kestrel::vision's services (linked
#                     privately: no kernel header but vision_node.hpp includes vision/). Boost.Asio
#                     stays inside src/ (pimpl).
kestrel_module(NAME flight
  SRCS
    src/io/vehicle_state.cpp src/flight_stack.cpp src/control_modes.cpp
    src/estimation/ekf.cpp src/estimation/eskf.cpp src/vision_flight_stack.cpp src/marker_landing.cpp src/cooperative.cpp
    src/control/flight_controller.cpp src/control/path.cpp
  DEPS kestrel::gis Eigen3::Eigen)

# Marker navigation (thesis 3.5): the marker map, the camera-to-body calibration and the pose of the
# body from the markers in view; the detector run on frames. The flight software's part that needs
# OpenCV and the vision module, kept out of kestrel::flight so that the flight stack stays OpenCV-free.
kestrel_module(NAME markernav
  SRCS src/estimation/marker_nav.cpp src/estimation/marker_navigator.cpp src/estimation/led_cube.cpp
  DEPS kestrel::flight kestrel::vision Eigen3::Eigen opencv_core opencv_calib3d)

kestrel_module(NAME sim
  SRCS
    src/sim/vehicle_params.cpp src/sim/rigid_body.cpp src/sim/sensors.cpp src/sim/simulated_vehicle.cpp
    src/sim/point_mass.cpp src/sim/faults.cpp
  DEPS kestrel::flight Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)

# The simulator's cameras: marker floors rendered by the vision renderer (or projected), the ground
# robot of cooperative navigation. Separate from kestrel::sim so that the simulator proper links no OpenCV.
kestrel_module(NAME simcamera
  SRCS src/sim/marker_camera.cpp src/sim/marker_camera_rendered.cpp src/sim/pad_camera.cpp src/sim/ground_robot.cpp
  DEPS kestrel::sim kestrel::markernav kestrel::vision Eigen3::Eigen)

kestrel_module(NAME kernel
  SRCS
    src/clock.cpp src/flight_node.cpp src/sim_server.cpp src/nodes.cpp src/vision_node.cpp
    src/flight_node/signals.cpp src/flight_node/monitoring.cpp src/flight_node/commands.cpp
    src/exec/executive.cpp
    src/failsafe/geofence.cpp src/failsafe/failsafe.cpp
    src/link/frame.cpp src/link/link.cpp src/link/tcp.cpp src/link/udp.cpp
    src/server/protocol.cpp src/server/command_server.cpp src/server/auth_limiter.cpp src/server/inbox.cpp
    src/server/command_ids.cpp
    src/mavlink/udp_socket.cpp src/mavlink/modes.cpp src/mavlink/mission_plan.cpp src/mavlink/mission_transfer.cpp
    src/mavlink/mavlink_server.cpp src/mavlink/mavlink_telemetry.cpp src/mavlink/mavlink_vehicle.cpp
  DEPS kestrel::flight kestrel::sim kestrel::hcsm kestrel::gis kestrel::reasoning kestrel::mavlink Eigen3::Eigen
  PRIVATE_DEPS kestrel::vision nlohmann_json::nlohmann_json Boost::headers Threads::Threads)

# The include check: at configure time, and again whenever the flight stack or the kernel (which holds
# the flight node) is re-archived after a change to one of their files.
include(${CMAKE_CURRENT_SOURCE_DIR}/flight_stack_includes.cmake)
foreach(target kestrel_flight kestrel_kernel)
  add_custom_command(TARGET ${target} PRE_LINK
    COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/flight_stack_includes.cmake
    COMMENT "kernel: the flight stack includes no simulator header" VERBATIM)
endforeach()
