# vision fuzz targets: the camera file (OpenCV FileStorage YAML), the image readers (PNG/JPEG header
# parsing and bounded decoding, the FLIR radiometric container) and the marker map file. The library
# is instrumented too, so coverage guides the fuzzer inside.
target_compile_options(kestrel_vision PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME vision_image_fuzzer SRCS image_fuzzer.cpp DEPS kestrel::vision)
kestrel_fuzzer(NAME vision_camera_fuzzer SRCS camera_fuzzer.cpp DEPS kestrel::vision)
# The marker map file reader (marker_map_io.cpp): JSON with every field checked, round trip exact.
kestrel_fuzzer(NAME vision_marker_map_fuzzer SRCS marker_map_fuzzer.cpp DEPS kestrel::vision)
# The SUMO FCD reader (fcd.cpp): bounded, every attribute checked, InputError with the line.
kestrel_fuzzer(NAME vision_fcd_fuzzer SRCS fcd_fuzzer.cpp DEPS kestrel::vision)
