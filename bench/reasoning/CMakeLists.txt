# reasoning benchmarks (docs/PERFORMANCE.md, section "reasoning").
kestrel_bench(NAME reasoning_bench SRCS chronicle_bench.cpp traffic_bench.cpp DEPS kestrel::reasoning)
