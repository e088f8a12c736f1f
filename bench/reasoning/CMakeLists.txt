# reasoning benchmarks (docs/PERFORMANCE.md, section "reasoning"): the chronicle engine on the standard
# traffic chronicles (their text and vocabulary come from kestrel::traffic).
kestrel_bench(NAME reasoning_bench SRCS chronicle_bench.cpp DEPS kestrel::reasoning kestrel::traffic)
