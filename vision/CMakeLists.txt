# vision: thermal imagery (radiometric FLIR frames and relative 8-bit ones), bounded image readers,
# and people/vehicle detection (the thesis pipeline and a small learned detector run through
# OpenCV's dnn module); camera models, geolocation, saliency and the synthetic sensors are the
# geometry half. Depends on core and OpenCV.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs dnn objdetect)
kestrel_require(OpenCV_FOUND "OpenCV (core, imgproc, imgcodecs, dnn, objdetect)" "libopencv-dev")
set(KESTREL_HAAR_DIR "/usr/share/opencv4/haarcascades" CACHE PATH "Haar cascades of Debian's opencv-data")
kestrel_module(NAME vision
  SRCS src/image_io.cpp
       src/image_header.cpp
       src/thermal.cpp
       src/flir.cpp
       src/detection.cpp
       src/detect_thesis.cpp
       src/detect_learned.cpp
       src/overlay.cpp
  DEPS kestrel::core opencv_core
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs opencv_dnn opencv_objdetect)
target_include_directories(kestrel_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(kestrel_vision PRIVATE
  KESTREL_VISION_MODEL_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models" KESTREL_HAAR_DIR="${KESTREL_HAAR_DIR}")
