// The synthetic colour and thermal sensors: ground baked once into rasters, frames by inverse
// mapping every pixel to the ground plane (ray grid x homography, cv::remap), objects splatted on
// top, then the sensor's blur, exposure, vignetting and noise in one pass.
#include "kestrel/vision/render.hpp"

#include <cmath>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "kestrel/gis/road_network.hpp"
#include "render_internal.hpp"

namespace kestrel::vision {

namespace detail {

PlaneCamera plane_camera(const CameraModel& cam, const VehiclePose& vehicle, const PtuAngles& ptu, const gis::LocalFrame& frame) {
  const CameraPose pose = camera_pose(cam, vehicle, ptu);
  const cv::Matx33d ned_to_enu(0, 1, 0, 1, 0, 0, 0, 0, -1);
  PlaneCamera pc;
  pc.cam = &cam;
  pc.cam_to_enu = ned_to_enu * pose.camera_to_ned;
  pc.enu_to_cam = pc.cam_to_enu.t();
  const gis::Enu c = frame.to_enu(pose.centre);
  pc.centre = {c.e_m, c.n_m, c.u_m};
  return pc;
}

void ground_maps(const RayGrid& grid, const PlaneCamera& pc, double e0, double n0, double res, cv::Mat& mapx, cv::Mat& mapy) {
  mapx.create(grid.size, CV_32F);
  mapy.create(grid.size, CV_32F);
  const cv::Matx33d& r = pc.cam_to_enu;
  const double ce = pc.centre[0], cn = pc.centre[1], cu = pc.centre[2];
  // For ray d = R r (r = (x, y, 1)): t = -cu / d_u, E = ce + t d_e, N = cn + t d_n. With w = d_u:
  // col * w = ((ce - e0) d_u - cu d_e) / res - w / 2, row * w = ((n0 - cn) d_u + cu d_n) / res - w / 2.
  double h[3][3];
  for (int j = 0; j < 3; ++j) {
    h[0][j] = ((ce - e0) * r(2, j) - cu * r(0, j)) / res - 0.5 * r(2, j);
    h[1][j] = ((n0 - cn) * r(2, j) + cu * r(1, j)) / res - 0.5 * r(2, j);
    h[2][j] = r(2, j);
  }
  const float h00 = float(h[0][0]), h01 = float(h[0][1]), h02 = float(h[0][2]);
  const float h10 = float(h[1][0]), h11 = float(h[1][1]), h12 = float(h[1][2]);
  const float h20 = float(h[2][0]), h21 = float(h[2][1]), h22 = float(h[2][2]);
  const bool above_ground = cu > 0;
  const size_t n = grid.x.size();
  auto* mx = mapx.ptr<float>();
  auto* my = mapy.ptr<float>();
  const float* gx = grid.x.data();
  const float* gy = grid.y.data();
  for (size_t i = 0; i < n; ++i) {
    const float w = h20 * gx[i] + h21 * gy[i] + h22;
    const bool hit = above_ground && w < -1e-6f;
    const float inv = hit ? 1.0f / w : 0.0f;
    mx[i] = hit ? (h00 * gx[i] + h01 * gy[i] + h02) * inv : -10.0f;
    my[i] = hit ? (h10 * gx[i] + h11 * gy[i] + h12) * inv : -10.0f;
  }
}

}  // namespace detail

const char* to_string(ObjectKind k) {
  switch (k) {
    case ObjectKind::Person: return "person";
    case ObjectKind::Dummy: return "dummy";
    case ObjectKind::Car: return "car";
    case ObjectKind::WarmPatch: return "warm_patch";
    case ObjectKind::LandingPad: return "landing_pad";
  }
  return "?";
}

void Scene::add_roads(const gis::RoadNetwork& net) {
  const gis::LocalFrame frame(origin);
  for (const auto& road : net.roads()) {
    SceneRoad r;
    r.width_m = road.width_m;
    for (const auto& p : road.geometry_wgs84) {
      const auto e = frame.to_enu(p);
      r.en_m.emplace_back(e.e_m, e.n_m);
    }
    if (r.en_m.size() >= 2) roads.push_back(std::move(r));
  }
}

namespace {

struct CameraSlot {
  CameraModel cam;
  Band band;
  SensorEffects fx;
  RayGrid grid;
  std::vector<float> gain;    // vignetting (and, for colour, exposure) per pixel
  std::vector<float> noise;   // per pixel (x3 for colour) plus kNoiseShift
  mutable cv::Mat mapx, mapy, work;
};

constexpr size_t kNoiseShift = 8192;

/// Smooth noise in [-1, 1]: a `cells` x `cells` random grid upsampled to `n` x `n`.
cv::Mat smooth_noise(cv::RNG& rng, int cells, int n) {
  cv::Mat small(cells, cells, CV_32F);
  rng.fill(small, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat big;
  cv::resize(small, big, {n, n}, 0, 0, cv::INTER_CUBIC);
  return big;
}

}  // namespace

struct Renderer::Impl {
  Scene scene;
  gis::LocalFrame frame;
  int n = 0;  // raster side
  cv::Mat ground_bgr, ground_c;
  cv::Vec3b border_bgr;
  float border_c = 0;
  std::vector<std::vector<detail::Part>> parts;
  std::vector<cv::Mat> markers;
  std::vector<std::unique_ptr<CameraSlot>> cams;

  explicit Impl(Scene s) : scene(std::move(s)), frame(scene.origin) {
    if (!(scene.ground_res_m > 0) || !(scene.half_extent_m > 0))
      throw std::invalid_argument("scene ground_res_m and half_extent_m must be positive");
    n = static_cast<int>(std::ceil(2 * scene.half_extent_m / scene.ground_res_m));
    if (n > 8000) throw std::invalid_argument("scene ground raster over 8000 x 8000 cells: raise ground_res_m");
    bake();
    build_parts();
  }

  void build_parts() {
    parts.clear();
    markers.clear();
    for (size_t i = 0; i < scene.objects.size(); ++i) {
      parts.push_back(detail::object_parts(scene, i));
      if (scene.objects[i].kind == ObjectKind::LandingPad) markers.push_back(detail::marker_texture(scene.objects[i].marker_id));
    }
  }

  void bake() {
    cv::RNG rng(scene.seed * 2654435761ULL + 1);
    const cv::Mat low = smooth_noise(rng, std::max(4, n / 200), n);   // ~20 m patches: grass vs. dirt
    const cv::Mat mid = smooth_noise(rng, std::max(8, n / 20), n);    // ~2 m tufts
    cv::Mat fine(n, n, CV_32F);
    rng.fill(fine, cv::RNG::UNIFORM, -1.0, 1.0);
    // Colour: grass (B, G, R) = (55, 115, 75) turning to dry earth (80, 110, 130) where `low` is high.
    cv::Mat dirt = cv::max(low, 0.0f);
    std::vector<cv::Mat> ch(3);
    const float grass[3] = {55, 115, 75}, earth[3] = {80, 110, 130};
    for (int c = 0; c < 3; ++c) {
      ch[static_cast<size_t>(c)] = grass[c] + (earth[c] - grass[c]) * dirt + 14 * mid + 10 * fine;
    }
    cv::Mat bgr;
    cv::merge(ch, bgr);
    bgr.convertTo(ground_bgr, CV_8UC3);
    ground_c = static_cast<float>(scene.ground_temperature_c) + 2.5f * low + 0.6f * mid + 0.2f * fine;
    const double e0 = -scene.half_extent_m, n0 = scene.half_extent_m, res = scene.ground_res_m;
    for (const auto& road : scene.roads) {
      std::vector<cv::Point> pts;
      for (const auto& p : road.en_m)
        pts.emplace_back(static_cast<int>(std::lround((p.x - e0) / res * 16)), static_cast<int>(std::lround((n0 - p.y) / res * 16)));
      const int thick = std::max(1, static_cast<int>(std::lround(road.width_m / res)));
      cv::polylines(ground_bgr, std::vector<std::vector<cv::Point>>{pts}, false, cv::Scalar(82, 82, 88), thick, cv::LINE_AA, 4);
      cv::polylines(ground_c, std::vector<std::vector<cv::Point>>{pts}, false, cv::Scalar(scene.road_temperature_c), thick,
                    cv::LINE_8, 4);
    }
    const cv::Scalar mean_bgr = cv::mean(ground_bgr);
    border_bgr = cv::Vec3b(cv::saturate_cast<uchar>(mean_bgr[0]), cv::saturate_cast<uchar>(mean_bgr[1]),
                           cv::saturate_cast<uchar>(mean_bgr[2]));
    border_c = static_cast<float>(cv::mean(ground_c)[0]);
  }
};

Renderer::Renderer(Scene scene) : impl_(std::make_unique<Impl>(std::move(scene))) {}
Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const Scene& Renderer::scene() const { return impl_->scene; }
void Renderer::set_objects(std::vector<SceneObject> objects) {
  impl_->scene.objects = std::move(objects);
  impl_->build_parts();
}
const CameraModel& Renderer::camera(int i) const { return impl_->cams.at(static_cast<size_t>(i))->cam; }

gis::LatLonAlt Renderer::to_wgs84(double e_m, double n_m, double u_m) const {
  return impl_->frame.to_geodetic(gis::Enu{e_m, n_m, u_m});
}

int Renderer::add_camera(const CameraModel& cam, Band band, const SensorEffects& fx) {
  auto slot = std::make_unique<CameraSlot>(CameraSlot{cam, band, fx, RayGrid(cam), {}, {}, {}, {}, {}});
  const cv::Size s = cam.image_size();
  const double cx = (s.width - 1) / 2.0, cy = (s.height - 1) / 2.0, r2max = cx * cx + cy * cy;
  slot->gain.resize(static_cast<size_t>(s.area()));
  const double scale = band == Band::Colour ? fx.exposure : 255.0 / (fx.thermal_max_c - fx.thermal_min_c);
  for (int v = 0; v < s.height; ++v)
    for (int u = 0; u < s.width; ++u) {
      const double r2 = ((u - cx) * (u - cx) + (v - cy) * (v - cy)) / r2max;
      slot->gain[static_cast<size_t>(v) * s.width + u] = static_cast<float>(scale * (1 - fx.vignetting * r2));
    }
  const size_t channels = band == Band::Colour ? 3 : 1;
  slot->noise.resize(static_cast<size_t>(s.area()) * channels + kNoiseShift);
  cv::RNG rng(impl_->scene.seed * 40503ULL + impl_->cams.size() * 977 + 3);
  cv::Mat noise(1, static_cast<int>(slot->noise.size()), CV_32F, slot->noise.data());
  rng.fill(noise, cv::RNG::NORMAL, 0.0, std::max(0.0, fx.noise_sigma));
  impl_->cams.push_back(std::move(slot));
  return static_cast<int>(impl_->cams.size() - 1);
}

void Renderer::render(int camera, const VehiclePose& vehicle, const PtuAngles& ptu, double t_s, cv::Mat& out) const {
  const CameraSlot& c = *impl_->cams.at(static_cast<size_t>(camera));
  const Impl& m = *impl_;
  const auto pc = detail::plane_camera(c.cam, vehicle, ptu, m.frame);
  detail::ground_maps(c.grid, pc, -m.scene.half_extent_m, m.scene.half_extent_m, m.scene.ground_res_m, c.mapx, c.mapy);
  const cv::Size s = c.cam.image_size();
  // Noise shift of this frame: a hash of the stamp (deterministic, different every frame).
  std::uint64_t bits = static_cast<std::uint64_t>(std::llround(t_s * 1e6)) ^ (m.scene.seed * 0x9E3779B97F4A7C15ULL);
  bits ^= bits >> 33;
  bits *= 0xff51afd7ed558ccdULL;
  bits ^= bits >> 33;
  const size_t shift = bits % kNoiseShift;
  if (c.band == Band::Colour) {
    cv::remap(m.ground_bgr, c.work, c.mapx, c.mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(m.border_bgr));
    detail::splat_objects(m.scene, m.parts, m.markers, pc, Band::Colour, 0, c.work);
    if (c.fx.blur_sigma_px > 0) cv::GaussianBlur(c.work, c.work, {3, 3}, c.fx.blur_sigma_px);
    out.create(s, CV_8UC3);
    const uchar* in = c.work.ptr<uchar>();
    uchar* o = out.ptr<uchar>();
    const float* noise = c.noise.data() + shift;
    const size_t n = static_cast<size_t>(s.area());
    for (size_t i = 0; i < n; ++i) {
      const float g = c.gain[i];
      for (size_t k = 0; k < 3; ++k) o[3 * i + k] = cv::saturate_cast<uchar>(in[3 * i + k] * g + noise[3 * i + k]);
    }
  } else {
    cv::remap(m.ground_c, c.work, c.mapx, c.mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(m.border_c));
    detail::splat_objects(m.scene, m.parts, m.markers, pc, Band::Thermal, c.fx.halo_c, c.work);
    if (c.fx.blur_sigma_px > 0) cv::GaussianBlur(c.work, c.work, {3, 3}, c.fx.blur_sigma_px);
    out.create(s, CV_8UC1);
    const float* in = c.work.ptr<float>();
    uchar* o = out.ptr<uchar>();
    const float* noise = c.noise.data() + shift;
    const float lo = static_cast<float>(c.fx.thermal_min_c);
    const size_t n = static_cast<size_t>(s.area());
    for (size_t i = 0; i < n; ++i) o[i] = cv::saturate_cast<uchar>((in[i] - lo) * c.gain[i] + noise[i]);
  }
}

void Renderer::render_at(int camera, const PoseAt& pose_at, double t_s, cv::Mat& out) const {
  const auto [vehicle, ptu] = pose_at(t_s - impl_->cams.at(static_cast<size_t>(camera))->cam.time_offset_s());
  render(camera, vehicle, ptu, t_s, out);
}

std::vector<VisibleObject> Renderer::visible(int camera, const VehiclePose& vehicle, const PtuAngles& ptu) const {
  const CameraSlot& c = *impl_->cams.at(static_cast<size_t>(camera));
  const auto pc = detail::plane_camera(c.cam, vehicle, ptu, impl_->frame);
  std::vector<VisibleObject> out;
  const cv::Rect image(0, 0, c.cam.image_size().width, c.cam.image_size().height);
  for (size_t i = 0; i < impl_->scene.objects.size(); ++i) {
    const auto& o = impl_->scene.objects[i];
    cv::Point2d centre;
    if (!pc.project({o.e_m, o.n_m, 0}, centre) || !c.cam.inside(centre)) continue;
    double x0 = centre.x, x1 = centre.x, y0 = centre.y, y1 = centre.y;
    for (const auto& part : impl_->parts[i])
      for (const auto& q : part.pts) {
        cv::Point2d px;
        if (!pc.project(q, px)) continue;
        x0 = std::min(x0, px.x), x1 = std::max(x1, px.x), y0 = std::min(y0, px.y), y1 = std::max(y1, px.y);
      }
    const cv::Rect box = cv::Rect(cv::Point(int(std::floor(x0)), int(std::floor(y0))), cv::Point(int(std::ceil(x1)) + 1, int(std::ceil(y1)) + 1)) & image;
    out.push_back({i, centre, box});
  }
  return out;
}

cv::Mat render_calibration_view(const RayGrid& grid, const CameraModel& camera, const cv::Mat& board, double res,
                                const VehiclePose& vehicle, const PtuAngles& ptu, const gis::LatLonAlt& centre) {
  const gis::LocalFrame frame(centre);
  const auto pc = detail::plane_camera(camera, vehicle, ptu, frame);
  cv::Mat mapx, mapy, out;
  detail::ground_maps(grid, pc, -board.cols * res / 2, board.rows * res / 2, res, mapx, mapy);
  cv::remap(board, out, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  return out;
}

void thermal_to_celsius(const cv::Mat& grey8, const SensorEffects& effects, cv::Mat& celsius) {
  grey8.convertTo(celsius, CV_32F, (effects.thermal_max_c - effects.thermal_min_c) / 255.0, effects.thermal_min_c);
}

}  // namespace kestrel::vision
