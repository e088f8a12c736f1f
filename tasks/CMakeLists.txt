# tasks: task procedures — area coverage planning and the push-button mission.
kestrel_module(NAME tasks
  SRCS src/area.cpp src/coverage.cpp src/mission.cpp src/mission_report.cpp src/mission_landing.cpp
       src/plan_read.cpp src/plan_write.cpp src/plan_flight.cpp src/plan_build.cpp
       src/sar_scene.cpp src/sar_plan.cpp src/sar_vision.cpp src/sar_mission.cpp src/sar_report.cpp
       src/failsafe.cpp src/resume.cpp src/inspection.cpp
       src/traffic_mission.cpp src/traffic_mission_truth.cpp src/traffic_mission_report.cpp
  DEPS kestrel::kernel kestrel::traffic kestrel::vision kestrel::gis kestrel::reasoning kestrel::core Eigen3::Eigen
  PRIVATE_DEPS kestrel::simcamera nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs)
target_include_directories(kestrel_tasks SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
