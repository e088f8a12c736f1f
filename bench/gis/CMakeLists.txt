# gis benchmarks: import, store load, nearest-road query (in-memory index vs SQLite R*Tree), map matching.
kestrel_bench(NAME gis_bench SRCS gis_bench.cpp DEPS kestrel::gis)
