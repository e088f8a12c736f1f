kestrel_bench(NAME mavlink_bench SRCS mavlink_bench.cpp DEPS kestrel::mavlink)
