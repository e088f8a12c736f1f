# vision: camera models and calibration, geolocation with covariance, the saliency map (Algorithm 1)
# and the synthetic colour/thermal sensors (geometry half); thermal imagery and detection (the other
# half). Depends on gis (geodesy, elevation) and OpenCV.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs calib3d aruco)
kestrel_require(OpenCV_FOUND "OpenCV (core, imgproc, imgcodecs, calib3d, aruco)" "libopencv-dev libopencv-contrib-dev")
kestrel_module(NAME vision
  SRCS src/camera.cpp
       src/camera_io.cpp
       src/geolocation.cpp
       src/saliency.cpp
       src/render.cpp
       src/render_objects.cpp
       src/render_scene_io.cpp
       src/calibration.cpp
  DEPS kestrel::gis kestrel::core opencv_core opencv_imgproc opencv_calib3d
  PRIVATE_DEPS nlohmann_json::nlohmann_json opencv_imgcodecs opencv_aruco)
target_include_directories(kestrel_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
