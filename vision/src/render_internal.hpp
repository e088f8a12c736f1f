// Internals of the synthetic sensors shared by render.cpp and render_objects.cpp: the camera's
// pose in a plane's ENU frame, projection of ENU points, the per-pixel ground mapping and the
// object outlines ("parts") splatted into frames.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"
#include "kestrel/vision/render.hpp"

namespace kestrel::vision::detail {

/// A camera placed in a local ENU frame whose ground is the plane u = 0.
struct PlaneCamera {
  const CameraModel* cam = nullptr;
  cv::Matx33d enu_to_cam;  ///< rotation of ENU vectors into the camera frame
  cv::Matx33d cam_to_enu;
  cv::Vec3d centre;        ///< ENU, metres
  bool project(const cv::Vec3d& enu, cv::Point2d& px) const { return cam->project(enu_to_cam * (enu - centre), px); }
  double depth(const cv::Vec3d& enu) const { return (enu_to_cam * (enu - centre))[2]; }
};

PlaneCamera plane_camera(const CameraModel& cam, const VehiclePose& vehicle, const PtuAngles& ptu, const gis::LocalFrame& frame);

/// Fills `mapx`/`mapy` (CV_32F, the camera's size) with the raster coordinates of the ground point
/// each pixel sees: the raster's pixel (0, 0) centre is at (e0 + res/2, n0 - res/2), rows go south.
/// Pixels whose ray misses the ground get -10 (outside any raster).
void ground_maps(const RayGrid& grid, const PlaneCamera& pc, double e0_m, double n0_m, double res_m, cv::Mat& mapx,
                 cv::Mat& mapy);

/// One piece of an object's outline: a polygon in ENU (or, with line_width_m > 0, a thick segment
/// from pts[0] to pts[1]) with its colour and temperature.
struct Part {
  std::vector<cv::Vec3d> pts;
  double line_width_m = 0;
  cv::Vec3b bgr;
  float temperature_c = 0;
  bool marker = false;  ///< a landing pad's face: the marker texture is warped onto pts[0..3]
};

/// The outline of an object (deterministic from the scene seed and the object's index).
std::vector<Part> object_parts(const Scene& scene, size_t index);

/// Splats the parts of every object in view into a colour (CV_8UC3) or temperature (CV_32F) frame.
void splat_objects(const Scene& scene, const std::vector<std::vector<Part>>& parts, const std::vector<cv::Mat>& markers,
                   const PlaneCamera& pc, Band band, double halo_c, cv::Mat& frame);

/// The marker texture of a landing pad (white border around an ArUco DICT_4X4_50 marker), CV_8UC1.
cv::Mat marker_texture(int marker_id);

}  // namespace kestrel::vision::detail
