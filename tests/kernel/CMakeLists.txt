kestrel_test(NAME kernel_control_modes_test SRCS control_modes_test.cpp DEPS kestrel::kernel)
