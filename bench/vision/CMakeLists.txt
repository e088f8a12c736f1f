# vision benchmarks (detection half): the learned and the thesis detector on HIT-UAV's 640x512
# held-out frames (decoded beforehand), and decoding alone. One OpenCV thread.
kestrel_bench(NAME vision_detect_bench SRCS detect_bench.cpp DEPS kestrel::vision)
