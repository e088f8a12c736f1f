// Ray-traced synthetic views of markers placed in 3-D (markers_render.hpp).
#include "kestrel/vision/markers_render.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace kestrel::vision {

namespace {

struct Placed {
  const MapMarker* m;
  cv::Matx33d r;  ///< marker -> camera
  cv::Vec3d t;
  double depth;
};

}  // namespace

cv::Mat render_markers(const CameraModel& camera, const cv::Vec3d& rvec, const cv::Vec3d& tvec,
                       const MarkerDictionary& dictionary, const std::vector<MapMarker>& markers,
                       const MarkerRenderOptions& opt, std::vector<RenderedMarker>* truth) {
  const cv::Size size = camera.image_size();
  const int ss = std::max(1, opt.supersample);
  const cv::Size big(size.width * ss, size.height * ss);
  cv::RNG rng(opt.seed * 2654435761u + 12345);
  // Background with a smooth texture (random coarse grid, upscaled).
  cv::Mat canvas(big, CV_32F, cv::Scalar(opt.background));
  if (opt.texture > 0) {
    cv::Mat coarse(size.height / 24 + 2, size.width / 24 + 2, CV_32F);
    rng.fill(coarse, cv::RNG::UNIFORM, -opt.texture, opt.texture);
    cv::Mat up;
    cv::resize(coarse, up, big, 0, 0, cv::INTER_CUBIC);
    canvas += up;
  }
  cv::Matx33d r_cw;
  cv::Rodrigues(rvec, r_cw);
  std::vector<Placed> placed;
  for (const auto& m : markers) {
    cv::Matx33d r_wm;
    cv::Rodrigues(m.rvec, r_wm);
    const cv::Matx33d r = r_cw * r_wm;
    const cv::Vec3d t = r_cw * m.tvec + tvec;
    placed.push_back({&m, r, t, t[2]});
  }
  std::sort(placed.begin(), placed.end(), [](const Placed& a, const Placed& b) { return a.depth > b.depth; });
  if (truth) truth->clear();
  const int bits = dictionary.marker_bits;
  const int q = std::max(0, opt.quiet_cells);
  const int cell_px = 32;
  for (const auto& p : placed) {
    const double h = p.m->size_m / 2, hq = h * (bits + 2 + 2 * q) / (bits + 2);
    RenderedMarker rm;
    rm.id = p.m->id;
    const cv::Vec3d o = p.r.t() * (-p.t);  // camera centre in the marker frame
    bool all_in = o[2] > 0;
    const cv::Vec3d sq[4] = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
    for (size_t k = 0; k < 4; ++k) {
      cv::Point2d px;
      all_in = camera.project(p.r * sq[k] + p.t, px) && camera.inside(px) && all_in;
      rm.corners[k] = px;
    }
    rm.visible = all_in;
    if (truth) truth->push_back(rm);
    if (o[2] <= 0) continue;  // seen from behind
    // The bounding box of the quiet zone's outline (sampled along the edges: distortion bends them).
    std::vector<cv::Point2f> outline;
    bool behind = false;
    for (int e = 0; e < 4 && !behind; ++e)
      for (int s = 0; s < 16; ++s) {
        const double a = -hq + 2 * hq * s / 16.0;
        const cv::Vec3d pts[4] = {{a, hq, 0}, {hq, -a, 0}, {-a, -hq, 0}, {-hq, a, 0}};
        const cv::Vec3d pc = p.r * pts[e] + p.t;
        cv::Point2d px;
        if (!camera.project(pc, px)) {
          behind = true;
          break;
        }
        outline.emplace_back(static_cast<float>(px.x), static_cast<float>(px.y));
      }
    if (behind) continue;  // partly behind the camera: left out
    const cv::Rect box = cv::Rect(cv::boundingRect(outline).tl() - cv::Point(2, 2), cv::boundingRect(outline).br() + cv::Point(3, 3)) &
                         cv::Rect(0, 0, size.width, size.height);
    if (box.area() <= 0) continue;
    const cv::Rect bbox(box.x * ss, box.y * ss, box.width * ss, box.height * ss);
    const cv::Mat code = dictionary.draw(p.m->id, (bits + 2) * cell_px, q);
    cv::Mat tex;
    code.convertTo(tex, CV_32F);
    const double tex_side = tex.cols;
    cv::Mat mapx(bbox.size(), CV_32F), mapy(bbox.size(), CV_32F);
    const cv::Matx33d rt = p.r.t();
    // Undistortion (iterative) on a grid of every kStep-th sample, bilinear in between: the lens
    // field is smooth, the interpolation error far below 1e-3 px.
    constexpr int kStep = 4;
    const int gw = bbox.width / kStep + 2, gh = bbox.height / kStep + 2;
    std::vector<cv::Point2d> grid(static_cast<size_t>(gw * gh));
    for (int gy = 0; gy < gh; ++gy)
      for (int gx = 0; gx < gw; ++gx)
        grid[static_cast<size_t>(gy * gw + gx)] = camera.undistort(
            cv::Point2d((bbox.x + gx * kStep + 0.5) / ss - 0.5, (bbox.y + gy * kStep + 0.5) / ss - 0.5));
    for (int y = 0; y < bbox.height; ++y) {
      auto* mx = mapx.ptr<float>(y);
      auto* my = mapy.ptr<float>(y);
      const int gy = y / kStep;
      const double fy = static_cast<double>(y - gy * kStep) / kStep;
      for (int x = 0; x < bbox.width; ++x) {
        const int gx = x / kStep;
        const double fx = static_cast<double>(x - gx * kStep) / kStep;
        const auto& g00 = grid[static_cast<size_t>(gy * gw + gx)];
        const auto& g01 = grid[static_cast<size_t>(gy * gw + gx + 1)];
        const auto& g10 = grid[static_cast<size_t>((gy + 1) * gw + gx)];
        const auto& g11 = grid[static_cast<size_t>((gy + 1) * gw + gx + 1)];
        const cv::Point2d n = (g00 * (1 - fx) + g01 * fx) * (1 - fy) + (g10 * (1 - fx) + g11 * fx) * fy;
        const cv::Vec3d d = rt * cv::Vec3d(n.x, n.y, 1.0);
        mx[x] = my[x] = -1e4f;
        if (std::abs(d[2]) < 1e-12) continue;
        const double s = -o[2] / d[2];
        if (s <= 0) continue;
        const double xm = o[0] + s * d[0], ym = o[1] + s * d[1];
        mx[x] = static_cast<float>((xm + hq) / (2 * hq) * tex_side - 0.5);
        my[x] = static_cast<float>((hq - ym) / (2 * hq) * tex_side - 0.5);
      }
    }
    cv::Mat roi = canvas(bbox);
    cv::remap(tex, roi, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
  }
  cv::Mat small;
  cv::resize(canvas, small, size, 0, 0, cv::INTER_AREA);
  if (opt.blur_sigma_px > 0) cv::GaussianBlur(small, small, cv::Size(0, 0), opt.blur_sigma_px);
  if (opt.noise_sigma > 0) {
    cv::Mat noise(size, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0, opt.noise_sigma);
    small += noise;
  }
  cv::Mat out;
  small.convertTo(out, CV_8U);
  return out;
}

}  // namespace kestrel::vision
