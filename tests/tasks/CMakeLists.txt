kestrel_test(NAME tasks_coverage_test SRCS coverage_test.cpp DEPS kestrel::tasks)
kestrel_test(NAME tasks_area_test SRCS area_test.cpp DEPS kestrel::tasks)
kestrel_test(NAME tasks_mission_test SRCS mission_test.cpp DEPS kestrel::tasks LABELS "unit;scenario")
