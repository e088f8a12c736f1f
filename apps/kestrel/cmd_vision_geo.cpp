// kestrel vision calibrate|geolocate|render: the geometry half of the vision services from the
// command line. Each verb writes overlays a person would look at into --out DIR (detected targets
// and rectified images; the ground plan of geolocated points with their 95 % ellipses; rendered
// frames with the ground truth boxed). Bad usage and bad input exit 2 naming the file or option
// and what was expected.
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "commands.hpp"
#include "kestrel/core/atomic_file.hpp"
#include "kestrel/core/latlon.hpp"
#include "kestrel/gis/road_network.hpp"
#include "kestrel/vision/calibration.hpp"
#include "kestrel/vision/geolocation.hpp"
#include "kestrel/vision/render.hpp"
#include "kestrel/vision/saliency.hpp"

namespace kestrel::cli {

namespace {

namespace fs = std::filesystem;
using namespace kestrel::vision;

/// "a,b,c" as exactly `n` finite numbers; UsageError naming the option otherwise.
std::vector<double> numbers(const std::string& text, size_t n, const std::string& option, const char* shape) {
  std::vector<double> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t comma = text.find(',', start);
    const std::string part = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    auto v = core::parse_number(part);
    if (!v) throw UsageError("option --" + option + " expects " + shape + ", got '" + text + "'");
    out.push_back(*v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (out.size() != n) throw UsageError("option --" + option + " expects " + shape + ", got '" + text + "'");
  return out;
}

VehiclePose vehicle_pose(const Args& a) {
  auto pose = a.get("pose");
  if (!pose) throw UsageError("needs --pose LAT,LON,ALT (degrees, metres above the ellipsoid)");
  const auto p = numbers(*pose, 3, "pose", "LAT,LON,ALT");
  VehiclePose v{{p[0], p[1], p[2]}, 0, 0, 0};
  if (!gis::is_valid(v.position)) throw UsageError("option --pose: latitude in [-90, 90], longitude in [-180, 180]");
  if (auto att = a.get("attitude")) {
    const auto r = numbers(*att, 3, "attitude", "ROLL,PITCH,YAW in degrees");
    v.roll_deg = r[0], v.pitch_deg = r[1], v.yaw_deg = r[2];
  }
  return v;
}

PtuAngles ptu_angles(const Args& a) {
  PtuAngles ptu;
  if (auto t = a.get("ptu")) {
    const auto r = numbers(*t, 2, "ptu", "PAN,TILT in degrees (tilt below the horizon, 90 = down)");
    ptu.pan_deg = r[0], ptu.tilt_deg = r[1];
  }
  return ptu;
}

CameraModel camera_option(const Args& a, const char* name = "camera") {
  auto path = a.get(name);
  if (!path) throw UsageError(std::string("needs --") + name + " CAMERA.yaml (OpenCV FileStorage)");
  return read_camera_yaml(*path);
}

cv::Mat read_image(const std::string& path, int flags = cv::IMREAD_UNCHANGED) {
  if (!fs::is_regular_file(path)) throw core::InputError(path, "no such image file");
  cv::Mat img;
  try {
    img = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    throw core::InputError(path, "an image OpenCV can decode (" + e.msg + ")");
  }
  if (img.empty()) throw core::InputError(path, "an image file OpenCV can decode (PNG, JPEG, TIFF, ...)");
  return img;
}

/// Image files named on the command line, folders expanded to their .png/.jpg/.jpeg/.tif files (sorted).
std::vector<std::string> image_paths(const std::vector<std::string>& inputs) {
  std::vector<std::string> out;
  for (const auto& in : inputs) {
    if (fs::is_directory(in)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(in)) {
        auto ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff") found.push_back(e.path().string());
      }
      std::sort(found.begin(), found.end());
      out.insert(out.end(), found.begin(), found.end());
    } else {
      out.push_back(in);
    }
  }
  return out;
}

void write_png(const fs::path& path, const cv::Mat& img) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", img, bytes)) throw std::runtime_error("cannot encode " + path.string());
  core::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

fs::path out_dir(const Args& a) {
  fs::path dir = a.get_or("out", "");
  if (!dir.empty()) fs::create_directories(dir);
  return dir;
}

Pattern pattern_option(const Args& a) {
  Pattern p;
  auto kind = parse_pattern_kind(a.get_or("pattern", "chessboard"));
  if (!kind) throw UsageError("option --pattern expects chessboard, circles or acircles");
  p.kind = *kind;
  p.cols = static_cast<int>(a.number("cols", p.kind == PatternKind::AsymmetricCircles ? 4 : 9));
  p.rows = static_cast<int>(a.number("rows", p.kind == PatternKind::AsymmetricCircles ? 11 : 6));
  p.spacing_m = a.number("spacing-m", p.spacing_m);
  if (p.cols < 2 || p.rows < 2 || p.cols > 100 || p.rows > 100 || !(p.spacing_m > 0))
    throw UsageError("--cols and --rows must be 2..100 and --spacing-m positive");
  return p;
}

std::vector<cv::Mat> read_images(const std::vector<std::string>& paths, cv::Size* size) {
  std::vector<cv::Mat> images;
  for (const auto& path : paths) {
    cv::Mat img = read_image(path, cv::IMREAD_GRAYSCALE);
    if (!images.empty() && img.size() != images.front().size())
      throw core::InputError(path, "an image of " + std::to_string(images.front().cols) + "x" +
                                       std::to_string(images.front().rows) + " pixels like the first, got " +
                                       std::to_string(img.cols) + "x" + std::to_string(img.rows));
    images.push_back(img);
  }
  if (size && !images.empty()) *size = images.front().size();
  return images;
}

constexpr const char* kCalibrateUsage =
    "usage: kestrel vision calibrate IMAGE|DIR... --yaml OUT.yaml [--pattern chessboard|circles|acircles]\n"
    "         [--cols 9 --rows 6 --spacing-m 0.025] [--name NAME] [--out DIR]\n"
    "         [--stereo A.yaml --images-a IMAGE|DIR...]   (the images' camera relative to camera A:\n"
    "          pairs in name order; its mounting is written from A's and the stereo extrinsics)\n"
    "  Writes OpenCV FileStorage YAML; prints {\"rms_px\",\"views\",\"used\",...}; --out gets\n"
    "  targets_NNN.png (the found target drawn) and undistorted_NNN.png per used view.\n";

}  // namespace

int vision_calibrate(const Words& w) {
  Args a(w, {"yaml", "pattern", "cols", "rows", "spacing-m", "name", "out", "stereo", "images-a"}, {});
  if (a.help()) { std::fputs(kCalibrateUsage, stdout); return kExitOk; }
  auto yaml = a.get("yaml");
  if (!yaml) throw UsageError("calibrate needs --yaml OUT.yaml");
  if (a.positionals().empty()) throw UsageError("calibrate needs calibration images (files or folders)");
  const Pattern p = pattern_option(a);
  const auto paths = image_paths(a.positionals());
  cv::Size size;
  const auto images = read_images(paths, &size);
  CalibrationResult result;
  try {
    result = calibrate_camera(images, p, a.get_or("name", "camera"));
  } catch (const std::invalid_argument& e) {
    throw core::InputError(a.positionals().front(), std::string(e.what()) + " (is the pattern --cols x --rows right?)");
  }
  nlohmann::json summary = {{"rms_px", result.rms_px},
                            {"views", images.size()},
                            {"used", result.used_views.size()},
                            {"fx", result.camera.camera_matrix()(0, 0)},
                            {"fy", result.camera.camera_matrix()(1, 1)},
                            {"cx", result.camera.camera_matrix()(0, 2)},
                            {"cy", result.camera.camera_matrix()(1, 2)},
                            {"distortion", result.camera.distortion()}};
  CameraModel cam = result.camera;
  if (auto other = a.get("stereo")) {
    const CameraModel ref = read_camera_yaml(*other);
    const auto ref_paths = image_paths(a.all("images-a"));
    if (ref_paths.size() != paths.size())
      throw UsageError("--images-a must name as many images as the positionals (" + std::to_string(paths.size()) + "), got " +
                       std::to_string(ref_paths.size()));
    const auto ref_images = read_images(ref_paths, nullptr);
    Extrinsics x;
    try {
      x = stereo_extrinsics(ref, ref_images, cam, images, p);
    } catch (const std::invalid_argument& e) {
      throw core::InputError(ref_paths.front(), e.what());
    }
    cam.set_mounting(mounting_from_extrinsics(ref.mounting(), x));
    cam.set_time_offset_s(ref.time_offset_s());
    summary["stereo_rms_px"] = x.rms_px;
    summary["translation_m"] = {x.translation_m[0], x.translation_m[1], x.translation_m[2]};
  }
  write_camera_yaml(*yaml, cam);
  const fs::path dir = out_dir(a);
  if (!dir.empty()) {
    const RayGrid grid(cam);
    for (size_t k = 0; k < result.used_views.size(); ++k) {
      cv::Mat colour;
      cv::cvtColor(images[result.used_views[k]], colour, cv::COLOR_GRAY2BGR);
      cv::drawChessboardCorners(colour, {p.cols, p.rows}, result.image_points[k], true);
      char name[64];
      std::snprintf(name, sizeof name, "targets_%03zu.png", result.used_views[k]);
      write_png(dir / name, colour);
      std::snprintf(name, sizeof name, "undistorted_%03zu.png", result.used_views[k]);
      write_png(dir / name, grid.undistort_image(images[result.used_views[k]]));
    }
    std::fprintf(stderr, "kestrel vision calibrate: overlays in %s\n", dir.string().c_str());
  }
  std::printf("%s\n", summary.dump().c_str());
  return kExitOk;
}

namespace {

constexpr const char* kGeolocateUsage =
    "usage: kestrel vision geolocate --camera CAM.yaml --pose LAT,LON,ALT [--attitude R,P,Y] [--ptu PAN,TILT]\n"
    "         --pixel U,V [--pixel U,V ...] [--ground-alt M | --elevation GRID.asc|.tif]\n"
    "         [--sigma-pos-m 1 --sigma-alt-m 1.5 --sigma-att-deg 1 --sigma-yaw-deg 2 --sigma-ptu-deg 0.5\n"
    "          --sigma-focal 0.01 --sigma-principal-px 3 --sigma-pixel-px 1.5 --sigma-ground-m 0]\n"
    "         [--to OTHER.yaml] [--image FRAME.png] [--out DIR]\n"
    "  Prints one JSON line per pixel: {\"pixel\",\"lat\",\"lon\",\"alt\",\"cov_ne_m2\",\"ellipse95\"} (or\n"
    "  \"hit\": false); with --to, also \"to_pixel\" and \"to_inside\": where the other camera on the same\n"
    "  PTU sees the point (eq. 2.14). --out gets points.geojson, ground.png (footprint and 95 % ellipses,\n"
    "  north up) and, with --image, image.png (the pixels marked).\n";

/// A north-up plan of the footprint and the points with their ellipses, 1 px = `m_per_px`.
cv::Mat ground_plan(const std::vector<gis::LatLonAlt>& footprint, const std::vector<GeolocatedPoint>& points,
                    const gis::LatLonAlt& centre) {
  const gis::LocalFrame f(centre);
  double extent = 10;
  for (const auto& q : footprint) {
    const auto e = f.to_enu(q);
    extent = std::max({extent, std::abs(e.e_m), std::abs(e.n_m)});
  }
  extent = std::min(extent * 1.1, 2000.0);
  const int size = 800;
  const double scale = size / (2 * extent);
  auto to_px = [&](const gis::LatLonAlt& q) {
    const auto e = f.to_enu(q);
    return cv::Point(static_cast<int>(size / 2 + e.e_m * scale), static_cast<int>(size / 2 - e.n_m * scale));
  };
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(40, 60, 40));
  std::vector<cv::Point> poly;
  for (const auto& q : footprint) poly.push_back(to_px(q));
  if (poly.size() >= 3) cv::polylines(img, std::vector<std::vector<cv::Point>>{poly}, true, cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
  cv::drawMarker(img, to_px(centre), cv::Scalar(255, 255, 0), cv::MARKER_CROSS, 14, 2);
  for (const auto& p : points) {
    const auto el = error_ellipse(p.cov_ne_m2());
    const cv::Point c = to_px(p.position);
    // bearing from north clockwise -> image angle from +x clockwise (y down): 90 - bearing... OpenCV
    // ellipse angles turn from +x towards +y, i.e. clockwise on screen; north is -y.
    cv::ellipse(img, c, cv::Size(std::max(1, int(el.semi_major_m * scale)), std::max(1, int(el.semi_minor_m * scale))),
                el.bearing_deg - 90, 0, 360, cv::Scalar(0, 200, 255), 1, cv::LINE_AA);
    cv::circle(img, c, 3, cv::Scalar(0, 0, 255), cv::FILLED, cv::LINE_AA);
  }
  char label[96];
  std::snprintf(label, sizeof label, "north up, %.0f m across", 2 * extent);
  cv::putText(img, label, {10, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  return img;
}

}  // namespace

int vision_geolocate(const Words& w) {
  Args a(w,
         {"camera", "pose", "attitude", "ptu", "pixel", "ground-alt", "elevation", "sigma-pos-m", "sigma-alt-m",
          "sigma-att-deg", "sigma-yaw-deg", "sigma-ptu-deg", "sigma-focal", "sigma-principal-px", "sigma-pixel-px",
          "sigma-ground-m", "image", "out", "to"},
         {});
  if (a.help()) { std::fputs(kGeolocateUsage, stdout); return kExitOk; }
  const CameraModel cam = camera_option(a);
  const VehiclePose v = vehicle_pose(a);
  const PtuAngles ptu = ptu_angles(a);
  const auto pixels = a.all("pixel");
  if (pixels.empty()) throw UsageError("geolocate needs at least one --pixel U,V");
  std::unique_ptr<gis::GroundModel> ground;
  if (auto grid = a.get("elevation")) {
    try {
      ground = std::make_unique<gis::ElevationGrid>(gis::ElevationGrid::load(*grid));
    } catch (const core::InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw core::InputError(*grid, e.what());
    }
  } else {
    ground = std::make_unique<gis::FlatGround>(a.number("ground-alt", 0));
  }
  GeolocationSigmas s;
  s.north_m = s.east_m = a.number("sigma-pos-m", 1.0);
  s.down_m = a.number("sigma-alt-m", 1.5);
  s.roll_deg = s.pitch_deg = a.number("sigma-att-deg", 1.0);
  s.yaw_deg = a.number("sigma-yaw-deg", 2.0);
  s.pan_deg = s.tilt_deg = a.number("sigma-ptu-deg", 0.5);
  s.focal_rel = a.number("sigma-focal", 0.01);
  s.principal_px = a.number("sigma-principal-px", 3);
  s.pixel_px = a.number("sigma-pixel-px", 1.5);
  s.ground_m = a.number("sigma-ground-m", 0);
  const CameraPose pose = camera_pose(cam, v, ptu);
  std::optional<CameraModel> other;
  if (a.get("to")) other = camera_option(a, "to");
  std::vector<GeolocatedPoint> points;
  std::vector<cv::Point2d> marked;
  nlohmann::json features = nlohmann::json::array();
  for (const auto& text : pixels) {
    const auto uv = numbers(text, 2, "pixel", "U,V in pixels");
    const cv::Point2d px(uv[0], uv[1]);
    if (!cam.inside(px))
      throw UsageError("--pixel " + text + " is outside the " + std::to_string(cam.image_size().width) + "x" +
                       std::to_string(cam.image_size().height) + " image");
    marked.push_back(px);
    nlohmann::json line = {{"pixel", {px.x, px.y}}};
    auto g = geolocate_with_covariance(cam, v, ptu, px, *ground, s);
    if (!g) {
      line["hit"] = false;
    } else {
      const auto el = error_ellipse(g->cov_ne_m2());
      const auto c = g->cov_ne_m2();
      line["hit"] = true;
      line["lat"] = g->position.lat_deg;
      line["lon"] = g->position.lon_deg;
      line["alt"] = g->position.alt_m;
      line["cov_ne_m2"] = {{c(0, 0), c(0, 1)}, {c(1, 0), c(1, 1)}};
      line["ellipse95"] = {{"semi_major_m", el.semi_major_m}, {"semi_minor_m", el.semi_minor_m}, {"bearing_deg", el.bearing_deg}};
      if (other) {
        if (auto q = world_to_pixel(*other, camera_pose(*other, v, ptu), g->position)) {
          line["to_pixel"] = {q->x, q->y};
          line["to_inside"] = other->inside(*q);
        } else {
          line["to_pixel"] = nullptr;
          line["to_inside"] = false;
        }
      }
      points.push_back(*g);
      features.push_back({{"type", "Feature"},
                          {"geometry", {{"type", "Point"}, {"coordinates", {g->position.lon_deg, g->position.lat_deg, g->position.alt_m}}}},
                          {"properties", {{"pixel", {px.x, px.y}}, {"ellipse95", line["ellipse95"]}}}});
    }
    std::printf("%s\n", line.dump().c_str());
  }
  const fs::path dir = out_dir(a);
  if (!dir.empty()) {
    core::write_file_atomic(dir / "points.geojson", nlohmann::json{{"type", "FeatureCollection"}, {"features", features}}.dump(1) + "\n");
    write_png(dir / "ground.png", ground_plan(camera_footprint(cam, pose, *ground), points, pose.centre));
    if (auto image = a.get("image")) {
      cv::Mat img = read_image(*image, cv::IMREAD_COLOR);
      if (img.size() != cam.image_size())
        throw core::InputError(*image, "an image of the camera's size " + std::to_string(cam.image_size().width) + "x" +
                                           std::to_string(cam.image_size().height));
      for (const auto& px : marked) cv::drawMarker(img, px, cv::Scalar(0, 0, 255), cv::MARKER_CROSS, 20, 2);
      write_png(dir / "image.png", img);
    }
    std::fprintf(stderr, "kestrel vision geolocate: overlays in %s\n", dir.string().c_str());
  }
  return kExitOk;
}

namespace {

constexpr const char* kRenderUsage =
    "usage: kestrel vision render --scene SCENE.json --camera CAM.yaml [--band thermal|colour] --pose LAT,LON,ALT\n"
    "         [--attitude R,P,Y] [--ptu PAN,TILT] [--roads NETWORK] [--t 0] [--frames 1 --dt 0.1 --velocity-ne VN,VE]\n"
    "         --out DIR\n"
    "       kestrel vision render --board chessboard|circles|acircles [--cols --rows --spacing-m] --camera CAM.yaml\n"
    "         [--views 12] [--seed 1] [--distance-m D] --out DIR     (calibration images)\n"
    "  Writes frame_NNNN.png, overlay_NNNN.png (ground truth boxed and named) and truth.jsonl (one line\n"
    "  per frame: objects in view with their boxes); or view_NN.png for --board.\n";

int render_board(const Args& a, CameraModel cam, const fs::path& dir) {
  cam.set_mounting({});  // the views' poses are the camera's own: no lever arms
  Pattern p = pattern_option(a);
  p.kind = *parse_pattern_kind(a.get_or("board", "chessboard"));
  const int px = 40;
  const bool thermal = p.kind != PatternKind::Chessboard;
  const cv::Mat board = pattern_image(p, px, thermal);
  const int views = static_cast<int>(a.number("views", 12));
  if (views < 1 || views > 500) throw UsageError("--views must be 1..500");
  // By default far enough that the board fills about two thirds of the image width.
  const double board_w_m = board.cols * p.spacing_m / px;
  const double dist = a.number("distance-m", 1.5 * board_w_m * cam.camera_matrix()(0, 0) / cam.image_size().width);
  cv::RNG rng(static_cast<std::uint64_t>(a.number("seed", 1)));
  const gis::LatLonAlt centre{58.4, 15.6, 0};
  const gis::LocalFrame f(centre);
  const RayGrid grid(cam);
  for (int i = 0; i < views; ++i) {
    VehiclePose v{f.to_geodetic(gis::Enu{rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), dist * rng.uniform(0.9, 1.1)}),
                  rng.uniform(-15.0, 15.0), rng.uniform(-15.0, 15.0), rng.uniform(-180.0, 180.0)};
    // Aim at the board: shift the camera so that its principal point sees the board's centre.
    const auto& k = cam.camera_matrix();
    if (auto seen = geolocate(cam, camera_pose(cam, v, {0, 90}), {k(0, 2), k(1, 2)}, gis::FlatGround(centre.alt_m))) {
      const auto off = f.to_enu(*seen);
      const auto at = f.to_enu(v.position);
      v.position = f.to_geodetic(gis::Enu{at.e_m - off.e_m, at.n_m - off.n_m, at.u_m});
    }
    cv::Mat img = render_calibration_view(grid, cam, board, p.spacing_m / px, v, {0, 90}, centre);
    if (thermal) cv::GaussianBlur(img, img, {5, 5}, 1.2);
    char name[32];
    std::snprintf(name, sizeof name, "view_%02d.png", i);
    write_png(dir / name, img);
  }
  std::fprintf(stderr, "kestrel vision render: %d calibration view(s) in %s\n", views, dir.string().c_str());
  return kExitOk;
}

}  // namespace

int vision_render(const Words& w) {
  Args a(w,
         {"scene", "camera", "band", "pose", "attitude", "ptu", "roads", "t", "frames", "dt", "velocity-ne", "out", "board",
          "cols", "rows", "spacing-m", "views", "seed", "distance-m"},
         {});
  if (a.help()) { std::fputs(kRenderUsage, stdout); return kExitOk; }
  const fs::path dir = out_dir(a);
  if (dir.empty()) throw UsageError("render needs --out DIR");
  const CameraModel cam = camera_option(a);
  if (a.get("board")) {
    if (!parse_pattern_kind(*a.get("board"))) throw UsageError("option --board expects chessboard, circles or acircles");
    return render_board(a, cam, dir);
  }
  auto scene_path = a.get("scene");
  if (!scene_path) throw UsageError("render needs --scene SCENE.json (or --board for calibration images)");
  Scene scene = read_scene_json(*scene_path);
  if (auto roads = a.get("roads")) scene.add_roads(gis::load_road_network(*roads));  // GisError is an InputError
  const std::string band_name = a.get_or("band", "thermal");
  if (band_name != "thermal" && band_name != "colour") throw UsageError("option --band expects thermal or colour");
  const Band band = band_name == "thermal" ? Band::Thermal : Band::Colour;
  Renderer r(std::move(scene));
  const int c = r.add_camera(cam, band);
  VehiclePose v0 = vehicle_pose(a);
  const PtuAngles ptu = ptu_angles(a);
  const int frames = static_cast<int>(a.number("frames", 1));
  if (frames < 1 || frames > 100000) throw UsageError("--frames must be 1..100000");
  const double dt = a.number("dt", 0.1), t0 = a.number("t", 0);
  std::vector<double> vel{0, 0};
  if (auto vn = a.get("velocity-ne")) vel = numbers(*vn, 2, "velocity-ne", "VN,VE in m/s");
  const gis::LocalFrame start(v0.position);
  core::LineLog truth(dir / "truth.jsonl");
  cv::Mat frame, overlay;
  for (int i = 0; i < frames; ++i) {
    const double t = t0 + i * dt;
    VehiclePose v = v0;
    v.position = start.to_geodetic(gis::Ned{vel[0] * i * dt, vel[1] * i * dt, 0});
    r.render(c, v, ptu, t, frame);
    char name[40];
    std::snprintf(name, sizeof name, "frame_%04d.png", i);
    write_png(dir / name, frame);
    if (frame.channels() == 1) cv::cvtColor(frame, overlay, cv::COLOR_GRAY2BGR);
    else overlay = frame.clone();
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : r.visible(c, v, ptu)) {
      const auto& so = r.scene().objects[o.index];
      cv::rectangle(overlay, o.box, cv::Scalar(0, 255, 255), 1);
      cv::putText(overlay, to_string(so.kind), o.box.tl() + cv::Point(0, -3), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(0, 255, 255), 1, cv::LINE_AA);
      const auto ll = r.to_wgs84(so.e_m, so.n_m);
      objects.push_back({{"index", o.index},
                         {"kind", to_string(so.kind)},
                         {"standing", so.standing},
                         {"lat", ll.lat_deg},
                         {"lon", ll.lon_deg},
                         {"centre_px", {o.centre_px.x, o.centre_px.y}},
                         {"box", {o.box.x, o.box.y, o.box.x + o.box.width - 1, o.box.y + o.box.height - 1}}});
    }
    std::snprintf(name, sizeof name, "overlay_%04d.png", i);
    write_png(dir / name, overlay);
    truth.line(nlohmann::json{{"frame", i}, {"t", t}, {"image", std::string(name).replace(0, 7, "frame")}, {"objects", objects}}.dump());
  }
  std::fprintf(stderr, "kestrel vision render: %d frame(s) in %s\n", frames, dir.string().c_str());
  return kExitOk;
}

}  // namespace kestrel::cli
