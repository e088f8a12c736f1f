kestrel_bench(NAME tasks_bench SRCS mission_bench.cpp DEPS kestrel::tasks)
