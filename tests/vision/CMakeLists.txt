# vision tests (GoogleTest, label unit): camera models and files, geolocation, saliency, renderer,
# calibration; CLI tests of the vision verbs.
kestrel_test(NAME vision_geolocation_test SRCS geolocation_test.cpp DEPS kestrel::vision)
kestrel_test(NAME vision_camera_test SRCS camera_test.cpp DEPS kestrel::vision)
