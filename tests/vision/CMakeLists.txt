# vision tests (GoogleTest, label unit): camera models and files, geolocation, saliency, renderer,
# calibration; CLI tests of the vision verbs.
kestrel_test(NAME vision_geolocation_test SRCS geolocation_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_camera_test SRCS camera_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_saliency_test SRCS saliency_test.cpp DEPS kestrel::vision nlohmann_json::nlohmann_json)
kestrel_test(NAME vision_render_test SRCS render_test.cpp DEPS kestrel::vision opencv_aruco)
kestrel_test(NAME vision_calibration_test SRCS calibration_test.cpp DEPS kestrel::vision)
