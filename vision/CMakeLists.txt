# vision: thermal imagery (radiometric FLIR frames and relative 8-bit ones), bounded image readers,
# people/vehicle detection (the thesis pipeline and a small learned detector run through OpenCV's dnn
# module), camera models and calibration, geolocation with covariance, the saliency map (Algorithm 1)
# and the synthetic colour/thermal sensors; fiducial markers (ArUco, AprilTag), their poses and maps.
# Depends on core, gis (geodesy, elevation), OpenCV and libapriltag.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs calib3d aruco dnn objdetect videoio)
kestrel_require(OpenCV_FOUND "OpenCV (core, imgproc, imgcodecs, calib3d, aruco, dnn, objdetect, videoio)" "libopencv-dev libopencv-contrib-dev")
# AprilTag 3 (libapriltag-dev): the AprilTag families of the marker detector (src/markers*.cpp).
pkg_check_modules(APRILTAG QUIET IMPORTED_TARGET apriltag)
kestrel_require(APRILTAG_FOUND "AprilTag 3" "libapriltag-dev")
set(KESTREL_HAAR_DIR "/usr/share/opencv4/haarcascades" CACHE PATH "Haar cascades of Debian's opencv-data")
# pugixml: the SUMO FCD reader (src/fcd.cpp).
if(TARGET pugixml::pugixml)
  set(KESTREL_PUGIXML pugixml::pugixml)
else()
  set(KESTREL_PUGIXML pugixml)
endif()
kestrel_module(NAME vision
  SRCS src/image_io.cpp
       src/image_header.cpp
       src/thermal.cpp
       src/flir.cpp
       src/detection.cpp
       src/detect_thesis.cpp
       src/detect_learned.cpp
       src/overlay.cpp
       src/camera.cpp
       src/camera_io.cpp
       src/yaml_subset.cpp
       src/geolocation.cpp
       src/saliency.cpp
       src/body_filter.cpp
       src/render.cpp
       src/render_objects.cpp
       src/render_scene_io.cpp
       src/calibration.cpp
       src/markers.cpp
       src/markers_dict.cpp
       src/markers_render.cpp
       src/marker_map.cpp
       src/marker_map_io.cpp
       src/markers_io.cpp
       src/fcd.cpp
       src/traffic_scene.cpp
       src/tracker.cpp
       src/tracker_measure.cpp
  DEPS kestrel::gis kestrel::core opencv_core opencv_imgproc opencv_calib3d
  PRIVATE_DEPS nlohmann_json::nlohmann_json ${KESTREL_PUGIXML} Eigen3::Eigen opencv_imgcodecs opencv_aruco opencv_dnn opencv_objdetect opencv_videoio PkgConfig::APRILTAG)
target_include_directories(kestrel_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(kestrel_vision PRIVATE KESTREL_HAAR_DIR="${KESTREL_HAAR_DIR}")
# The learned detector's model (models/*.onnx + *.json) is data, found at run time by the caller
# (LearnedDetectorConfig::model_dir): installed to share/kestrel/models beside the charts.
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/models/ DESTINATION ${CMAKE_INSTALL_DATADIR}/kestrel/models
  FILES_MATCHING PATTERN "*.onnx" PATTERN "*.json")
