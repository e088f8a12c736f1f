kestrel_bench(NAME kernel_bench SRCS kernel_bench.cpp DEPS kestrel::kernel kestrel::hcsm Threads::Threads)
