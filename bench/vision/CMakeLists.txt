# vision benchmarks (geometry half): saliency map update, synthetic sensor frames, geolocation.
kestrel_bench(NAME vision_saliency_bench SRCS saliency_bench.cpp DEPS kestrel::vision)
kestrel_bench(NAME vision_render_bench SRCS render_bench.cpp DEPS kestrel::vision)
