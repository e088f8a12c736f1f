# vision benchmarks: detection (the learned and the thesis detector on HIT-UAV's 640x512 held-out
# frames, decoded beforehand, one OpenCV thread), saliency map update, synthetic sensor frames;
# marker detection on the ArUco / AprilTag photos against OpenCV's default detector.
kestrel_bench(NAME vision_saliency_bench SRCS saliency_bench.cpp DEPS kestrel::vision)
kestrel_bench(NAME vision_render_bench SRCS render_bench.cpp DEPS kestrel::vision)
kestrel_bench(NAME vision_tracker_bench SRCS tracker_bench.cpp DEPS kestrel::vision)
kestrel_bench(NAME vision_detect_bench SRCS detect_bench.cpp DEPS kestrel::vision)
kestrel_bench(NAME vision_markers_bench SRCS markers_bench.cpp DEPS kestrel::vision opencv_aruco opencv_imgcodecs)
