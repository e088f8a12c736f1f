// Fiducial markers (thesis chapter 3): square ArUco and AprilTag markers found in a grey image, their
// four corners refined to sub-pixel accuracy and the marker's pose in the camera frame by IPPE for
// squares (both solutions of the planar ambiguity, with a test of which is which), the choice of the
// marker to trust in a frame (largest or best-conditioned), and boards (several markers of known
// layout, one pose). ArUco dictionaries run through OpenCV contrib's aruco module (4.6); AprilTag
// families through the AprilTag 3 library (libapriltag), whose corners match the reference detector.
//
// Conventions: corners are in OpenCV's order, clockwise in the image starting at the marker's
// top-left (as drawn upright): 0 top-left, 1 top-right, 2 bottom-right, 3 bottom-left. The marker's
// frame has its origin at the centre, x to the right, y up, z out of the face towards the viewer
// (OpenCV's SOLVEPNP_IPPE_SQUARE convention): corner 0 is (-s/2, s/2, 0). A pose (rvec, tvec) maps
// marker-frame points into the camera frame (x right, y down, z forward): p_cam = R(rvec) p + tvec.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "kestrel/vision/camera.hpp"

namespace kestrel::vision {

namespace detail {
struct DictionaryImpl;
}

/// A marker dictionary (the set of codes and their bit size), by OpenCV's names.
struct MarkerDictionary {
  std::string name;     ///< "DICT_6X6_250", "DICT_APRILTAG_36h11", or the file a custom one came from
  int marker_bits = 0;  ///< cells along a side inside the black border (6 for 6x6, 6 for 36h11)
  int size = 0;         ///< number of markers (ids 0 .. size-1)
  bool apriltag = false;  ///< an AprilTag family (detected by libapriltag)
  std::shared_ptr<const detail::DictionaryImpl> impl;

  /// One of OpenCV's predefined dictionaries by name (DICT_4X4_50 ... DICT_7X7_1000,
  /// DICT_ARUCO_ORIGINAL, DICT_APRILTAG_16h5/25h9/36h10/36h11). Throws core::InputError (source
  /// "--dict") on an unknown name, listing the known ones.
  static MarkerDictionary by_name(std::string_view name);
  /// A custom ArUco dictionary from OpenCV's YAML (nmarkers, markersize, marker_<i>: bit strings).
  /// Throws core::InputError naming the file and what was expected.
  static MarkerDictionary from_file(const std::string& path);
  /// Every name by_name accepts.
  static std::vector<std::string> known_names();

  /// The image of marker `id` with its black border, `side_px` pixels square, and a white quiet
  /// zone of `quiet_cells` cells around it (CV_8UC1). Throws std::out_of_range on a bad id.
  cv::Mat draw(int id, int side_px, int quiet_cells = 0) const;
};

/// One solution of a marker's pose: marker frame to camera frame.
struct MarkerPose {
  cv::Vec3d rvec{0, 0, 0};
  cv::Vec3d tvec{0, 0, 0};
  double reprojection_px = 0;  ///< RMS distance of the 4 reprojected corners from the detected ones
};

struct MarkerObservation {
  int id = -1;
  std::array<cv::Point2f, 4> corners{};  ///< pixels, OpenCV order (see above)
  MarkerPose best;         ///< the solution with the smaller reprojection error
  MarkerPose alternative;  ///< the other IPPE solution (the planar ambiguity's mirror)
  /// The two solutions cannot be told apart: alternative.reprojection_px <
  /// ambiguity_ratio * max(best.reprojection_px, noise_floor_px).
  bool ambiguous = false;
  double area_px = 0;  ///< area of the corner quadrilateral
};

class MarkerDetector {
 public:
  struct Options {
    /// Detect on an image shrunk by this factor (1 = full size), then refine the corners at full
    /// resolution (cornerSubPix): much faster on large markers, same corner accuracy.
    double downscale = 1.0;
    /// Adaptive-threshold window sizes (ArUco): min, max, step, and the threshold's offset below
    /// the local mean. OpenCV's defaults are 3, 23, 10 (three thresholded images) and 7; ours, one
    /// 7-pixel window and 20, find the same markers on the real photos at a third of the time
    /// (docs/PERFORMANCE.md): most of the time goes into tracing the contours of the thresholded
    /// image, and a larger offset leaves fewer texture contours. The price: a marker whose black
    /// and white cells differ by less than about 40 grey levels is missed (use 7 for such).
    int adaptive_win_min = 7, adaptive_win_max = 7, adaptive_win_step = 10;
    double adaptive_constant = 20;
    /// When the thresholds above find no marker in a frame, look again with OpenCV's defaults
    /// (windows 3, 13, 23 px, offset 7): a dim or low-contrast frame costs a second pass (about
    /// 10 ms at 640x480) instead of being reported empty. Off: one pass, whatever it finds.
    bool low_contrast_retry = true;
    /// Smallest and largest marker perimeter relative to the image's larger side (OpenCV 0.03, 4).
    double min_perimeter_rate = 0.03, max_perimeter_rate = 4.0;
    /// OpenCV 4.6's ArUco 3 mode (useAruco3Detection: thresholds a shrunk image whose size follows
    /// the smallest marker expected).
    bool aruco3 = false;
    /// Sub-pixel corner refinement at full resolution: window half-size (pixels, 0 = none) and
    /// the iteration limits.
    int subpix_window = 5;
    int subpix_iterations = 30;
    double subpix_epsilon = 0.01;
    /// AprilTag (libapriltag's quad_decimate, quad_sigma, refine_edges; one thread). The defaults
    /// are the reference detector's settings of the gold tables (refine_edges moves corners by up
    /// to 2.3 px on the real photos; decimating by 2 loses a third of the small tags there).
    float april_decimate = 1.0f, april_sigma = 0.0f;
    bool april_refine_edges = false;
    /// The ambiguity test of the two IPPE solutions (see MarkerObservation::ambiguous).
    double ambiguity_ratio = 2.0;
    double noise_floor_px = 0.15;
    /// Leave out markers whose id is not in this list (empty: keep all).
    std::vector<int> ids;
  };

  /// `size_m`: the side of the black square (the marker's outer border), metres. Throws
  /// std::invalid_argument on a non-positive size.
  MarkerDetector(MarkerDictionary dictionary, double size_m, Options options);
  MarkerDetector(MarkerDictionary dictionary, double size_m) : MarkerDetector(std::move(dictionary), size_m, Options{}) {}
  ~MarkerDetector();
  MarkerDetector(MarkerDetector&&) noexcept;
  MarkerDetector& operator=(MarkerDetector&&) noexcept;

  /// Every marker in `image` (CV_8UC1, or CV_8UC3 BGR converted here) with its pose seen by
  /// `camera` (intrinsics and distortion; the image need not be undistorted), sorted by id then
  /// position. Not thread-safe for AprilTag dictionaries (libapriltag's detector holds state):
  /// use one detector per thread.
  std::vector<MarkerObservation> detect(const cv::Mat& image, const CameraModel& camera) const;
  /// Only the corners (no pose): for callers without a calibration.
  std::vector<MarkerObservation> detect_corners(const cv::Mat& image) const;
  /// Both IPPE poses of a marker with these corners (fills best, alternative, ambiguous, area_px).
  void estimate_pose(MarkerObservation& obs, const CameraModel& camera) const;

  const MarkerDictionary& dictionary() const { return dict_; }
  double size_m() const { return size_m_; }
  const Options& options() const { return opt_; }
  /// The marker's corners in its own frame (see the conventions above).
  std::array<cv::Point3f, 4> object_corners() const;

 private:
  struct Impl;
  MarkerDictionary dict_;
  double size_m_;
  Options opt_;
  std::unique_ptr<Impl> impl_;
};

/// Which marker a frame's pose should rest on.
enum class MarkerChoice {
  Largest,        ///< the largest in the image (most pixels per metre)
  BestConditioned ///< unambiguous first, then the largest ratio of the two solutions' errors, then area
};
/// The chosen observation, or nullptr when `obs` is empty.
const MarkerObservation* choose_marker(const std::vector<MarkerObservation>& obs, MarkerChoice choice);

/// Several markers of known layout on one rigid plane: each id's four corners in the board frame.
struct MarkerBoard {
  std::map<int, std::array<cv::Point3f, 4>> corners;
  /// OpenCV's GridBoard: `cols` x `rows` markers of side `marker_m` separated by `gap_m`, ids from
  /// `first_id` row by row from the top-left; board frame origin at the bottom-left corner, x right,
  /// y up, z out of the board (as cv::aruco::GridBoard::create).
  static MarkerBoard grid(int cols, int rows, double marker_m, double gap_m, int first_id = 0);
};

struct BoardPose {
  cv::Vec3d rvec, tvec;  ///< board frame to camera frame
  double reprojection_px = 0;  ///< RMS over every corner used
  int markers_used = 0;
};
/// The board's pose from every observed marker that belongs to it (all their corners together,
/// IPPE for the planar start then Levenberg-Marquardt refinement); nullopt when none is seen.
std::optional<BoardPose> estimate_board_pose(const MarkerBoard& board, const std::vector<MarkerObservation>& obs,
                                             const CameraModel& camera);

}  // namespace kestrel::vision
