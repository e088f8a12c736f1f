kestrel_test(NAME core_test SRCS input_error_test.cpp atomic_file_test.cpp latlon_test.cpp DEPS kestrel::core)
