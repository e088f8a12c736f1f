# tasks fuzz target: the QGroundControl .plan reader. The library is instrumented too.
target_compile_options(kestrel_tasks PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME tasks_plan_fuzzer SRCS plan_fuzzer.cpp DEPS kestrel::tasks)
