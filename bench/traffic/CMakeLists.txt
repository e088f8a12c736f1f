# traffic benchmarks (docs/PERFORMANCE.md, section "traffic"): `kestrel traffic` end to end through
# traffic::run, the pipeline alone on matched positions, memory over an hour-long stream.
kestrel_bench(NAME traffic_bench SRCS traffic_bench.cpp DEPS kestrel::traffic)
