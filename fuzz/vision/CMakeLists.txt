# vision fuzz targets: the camera file (OpenCV FileStorage YAML) and the image readers (PNG/JPEG header parsing and bounded decoding, the FLIR
# radiometric container). The library is instrumented too, so coverage guides the fuzzer inside.
target_compile_options(kestrel_vision PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
kestrel_fuzzer(NAME vision_image_fuzzer SRCS image_fuzzer.cpp DEPS kestrel::vision)
kestrel_fuzzer(NAME vision_camera_fuzzer SRCS camera_fuzzer.cpp DEPS kestrel::vision)
