# hcsm tests: unit tests (also run under ASan/UBSan), the conformance suites (label `conformance`)
# and CLI golden tests (label `cli`).
kestrel_test(NAME hcsm_value_test SRCS value_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_expression_test SRCS native/expression_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_loader_test SRCS loader_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_interpreter_test SRCS interpreter_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_mission_test SRCS mission_test.cpp DEPS kestrel::hcsm)
kestrel_test(NAME hcsm_w3c_test SRCS conformance/w3c_test.cpp DEPS kestrel::hcsm LABELS conformance)
kestrel_test(NAME hcsm_scion_test SRCS conformance/scion_test.cpp DEPS kestrel::hcsm LABELS conformance)
