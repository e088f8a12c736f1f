# kernel tests: unit tests of each part, scenarios in virtual time, sockets on 127.0.0.1 port 0.
kestrel_test(NAME kernel_control_modes_test SRCS control_modes_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_sim_test SRCS sim_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_link_test SRCS link_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_protocol_test SRCS protocol_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_command_server_test SRCS command_server_test.cpp DEPS kestrel::kernel)
kestrel_test(NAME kernel_scenario_test SRCS scenario_test.cpp DEPS kestrel::kernel kestrel::hcsm LABELS "unit;scenario")
