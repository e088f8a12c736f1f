# kernel: periodic executive, control modes, vehicle simulator, flight node running an HCSM chart.
kestrel_module(NAME kernel
  SRCS src/clock.cpp src/vehicle.cpp src/control_modes.cpp src/flight_node.cpp
  DEPS kestrel::hcsm kestrel::gis kestrel::reasoning Eigen3::Eigen)
