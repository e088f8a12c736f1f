// The objects of a synthetic scene as outlines in 3-D (people and dummies lying or standing, cars
// with warm engines, warm patches, landing pads with markers), projected and splatted into frames.
#include <cmath>
#include <numbers>

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include "render_internal.hpp"

namespace kestrel::vision::detail {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<cv::Vec3d> ellipse(const cv::Vec3d& c, const cv::Vec3d& a_dir, double a, const cv::Vec3d& b_dir, double b,
                               int n = 16) {
  std::vector<cv::Vec3d> out;
  out.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = 2 * std::numbers::pi * i / n;
    out.push_back(c + a_dir * (a * std::cos(t)) + b_dir * (b * std::sin(t)));
  }
  return out;
}

std::vector<cv::Vec3d> rect(const cv::Vec3d& c, const cv::Vec3d& fwd, double half_len, const cv::Vec3d& right,
                            double half_w) {
  return {c + fwd * half_len - right * half_w, c + fwd * half_len + right * half_w, c - fwd * half_len + right * half_w,
          c - fwd * half_len - right * half_w};
}

void person_parts(const SceneObject& o, const cv::Vec3d& p, const cv::Vec3d& fwd, const cv::Vec3d& right,
                  bool dummy, double ground_c, std::vector<Part>& parts) {
  const float skin = static_cast<float>(o.temperature_c);
  // Clothing sits between the skin and the air; a dummy is one temperature throughout.
  const float cloth = dummy ? skin : static_cast<float>(ground_c + 0.85 * (o.temperature_c - ground_c));
  const cv::Vec3b face = dummy ? o.colour_bgr : cv::Vec3b(110, 140, 195);
  const cv::Vec3d up(0, 0, 1);
  if (o.standing) {
    parts.push_back({{p + up * 0.05, p + up * 1.4}, 0.42, o.colour_bgr, cloth, false});
    parts.push_back({ellipse(p + up * 1.45, right, 0.24, fwd, 0.13), 0, o.colour_bgr, cloth, false});
    parts.push_back({ellipse(p + up * 1.7, right, 0.11, fwd, 0.12, 12), 0, face, skin, false});
  } else {
    parts.push_back({ellipse(p - fwd * 0.12 + up * 0.12, fwd, 0.78, right, 0.23), 0, o.colour_bgr, cloth, false});
    parts.push_back({ellipse(p + fwd * 0.3 + up * 0.15, right, 0.27, fwd, 0.14), 0, o.colour_bgr, cloth, false});
    parts.push_back({ellipse(p + fwd * 0.8 + up * 0.12, fwd, 0.12, right, 0.1, 12), 0, face, skin, false});
  }
}

}  // namespace

std::vector<Part> object_parts(const Scene& scene, size_t index) {
  const SceneObject& o = scene.objects[index];
  const double h = o.heading_deg * kDeg;
  const cv::Vec3d p(o.e_m, o.n_m, 0), fwd(std::sin(h), std::cos(h), 0), right(std::cos(h), -std::sin(h), 0);
  const cv::Vec3d up(0, 0, 1);
  std::vector<Part> parts;
  switch (o.kind) {
    case ObjectKind::Person: person_parts(o, p, fwd, right, false, scene.ground_temperature_c, parts); break;
    case ObjectKind::Dummy: person_parts(o, p, fwd, right, true, scene.ground_temperature_c, parts); break;
    case ObjectKind::Car: {
      const float body = static_cast<float>(scene.ground_temperature_c + 3);
      const cv::Vec3b paint = o.colour_bgr;
      const cv::Vec3b glass(50, 45, 40);
      parts.push_back({rect(p + up * 0.9, fwd, 2.2, right, 0.9), 0, paint, body, false});
      parts.push_back({rect(p + fwd * 1.55 + up * 0.92, fwd, 0.6, right, 0.85), 0, paint, static_cast<float>(o.temperature_c), false});
      parts.push_back({rect(p - fwd * 0.3 + up * 1.45, fwd, 1.1, right, 0.78), 0, glass, body - 1.0f, false});
      break;
    }
    case ObjectKind::WarmPatch: {
      cv::RNG rng(scene.seed * 7919 + index * 104729 + 17);
      std::vector<cv::Vec3d> pts;
      const double r = o.size_m / 2;
      for (int i = 0; i < 12; ++i) {
        const double t = 2 * std::numbers::pi * i / 12;
        const double rr = r * rng.uniform(0.7, 1.0);
        pts.push_back(p + fwd * (rr * std::cos(t)) + right * (rr * std::sin(t)) + up * 0.01);
      }
      parts.push_back({pts, 0, o.colour_bgr, static_cast<float>(o.temperature_c), false});
      break;
    }
    case ObjectKind::LandingPad:
      parts.push_back({rect(p + up * 0.02, fwd, o.size_m / 2, right, o.size_m / 2), 0, cv::Vec3b(255, 255, 255),
                       static_cast<float>(o.temperature_c), true});
      break;
  }
  return parts;
}

cv::Mat marker_texture(int marker_id) {
  const auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Mat marker;
  cv::aruco::drawMarker(dict, marker_id, 120, marker, 1);
  cv::Mat tex(160, 160, CV_8U, cv::Scalar(255));
  marker.copyTo(tex(cv::Rect(20, 20, 120, 120)));
  return tex;
}

namespace {

bool project_all(const PlaneCamera& pc, const std::vector<cv::Vec3d>& pts, std::vector<cv::Point>& out,
                 std::vector<cv::Point2f>* exact = nullptr) {
  out.clear();
  if (exact) exact->clear();
  for (const auto& q : pts) {
    cv::Point2d px;
    if (!pc.project(q, px)) return false;
    if (std::abs(px.x) > 1e5 || std::abs(px.y) > 1e5) return false;
    out.emplace_back(static_cast<int>(std::lround(px.x * 16)), static_cast<int>(std::lround(px.y * 16)));
    if (exact) exact->emplace_back(static_cast<float>(px.x), static_cast<float>(px.y));
  }
  return true;
}

cv::Scalar value(const Part& p, Band band, float temperature) {
  return band == Band::Colour ? cv::Scalar(p.bgr[0], p.bgr[1], p.bgr[2]) : cv::Scalar(temperature);
}

void draw_part(const Part& part, const PlaneCamera& pc, Band band, float temperature, double grow,
               const std::vector<cv::Mat>& markers, int marker_index, cv::Mat& frame) {
  std::vector<cv::Point> poly;
  std::vector<cv::Point2f> exact;
  std::vector<cv::Vec3d> pts = part.pts;
  if (grow != 1 && part.line_width_m == 0) {
    cv::Vec3d c(0, 0, 0);
    for (const auto& q : pts) c += q;
    c *= 1.0 / static_cast<double>(pts.size());
    for (auto& q : pts) q = c + (q - c) * grow;
  }
  if (!project_all(pc, pts, poly, &exact)) return;
  const int line_type = band == Band::Colour ? cv::LINE_AA : cv::LINE_8;
  if (part.line_width_m > 0) {
    const double depth = pc.depth((pts[0] + pts[1]) * 0.5);
    const double w_px = pc.cam->camera_matrix()(0, 0) * part.line_width_m * grow / std::max(depth, 0.1);
    cv::line(frame, poly[0], poly[1], value(part, band, temperature), std::max(1, static_cast<int>(std::lround(w_px))),
             line_type, 4);
    return;
  }
  if (part.marker && marker_index >= 0 && grow == 1) {
    const cv::Rect bound = cv::boundingRect(exact) & cv::Rect(0, 0, frame.cols, frame.rows);
    if (bound.area() <= 0) return;
    const cv::Mat& tex = markers[static_cast<size_t>(marker_index)];
    const float s = static_cast<float>(tex.cols - 1);
    const std::vector<cv::Point2f> src{{0, 0}, {s, 0}, {s, s}, {0, s}};  // marker top towards the heading
    std::vector<cv::Point2f> dst;
    for (const auto& q : exact) dst.push_back(q - cv::Point2f(static_cast<float>(bound.x), static_cast<float>(bound.y)));
    const cv::Mat h = cv::getPerspectiveTransform(src, dst);
    cv::Mat face;
    if (band == Band::Colour) {
      cv::cvtColor(tex, face, cv::COLOR_GRAY2BGR);
    } else {
      tex.convertTo(face, CV_32F, -4.0 / 255.0, temperature + 4.0);  // black cells 4 degrees warmer
    }
    cv::Mat roi = frame(bound);
    cv::warpPerspective(face, roi, h, bound.size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    return;
  }
  cv::fillPoly(frame, std::vector<std::vector<cv::Point>>{poly}, value(part, band, temperature), line_type, 4);
}

}  // namespace

void splat_objects(const Scene& scene, const std::vector<std::vector<Part>>& parts, const std::vector<cv::Mat>& markers,
                   const PlaneCamera& pc, Band band, double halo_c, cv::Mat& frame) {
  const cv::Size size = pc.cam->image_size();
  const double margin = 0.5 * std::max(size.width, size.height);
  // Far objects first, so nearer ones cover them.
  std::vector<std::pair<double, size_t>> order;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const auto& o = scene.objects[i];
    cv::Point2d c;
    const cv::Vec3d p(o.e_m, o.n_m, 0.5);
    if (!pc.project(p, c)) continue;
    if (c.x < -margin || c.y < -margin || c.x > size.width + margin || c.y > size.height + margin) continue;
    order.emplace_back(-pc.depth(p), i);
  }
  std::sort(order.begin(), order.end());
  int marker_index = 0;
  std::vector<int> marker_of(scene.objects.size(), -1);
  for (size_t i = 0; i < scene.objects.size(); ++i)
    if (scene.objects[i].kind == ObjectKind::LandingPad) marker_of[i] = marker_index++;
  for (const auto& [neg_depth, i] : order) {
    (void)neg_depth;
    if (band == Band::Thermal && halo_c > 0) {
      // Uncooled microbolometers draw a cool halo around warm objects.
      for (const auto& part : parts[i])
        if (part.temperature_c > scene.ground_temperature_c + 5)
          draw_part(part, pc, band, static_cast<float>(scene.ground_temperature_c - halo_c), 1.7, markers, -1, frame);
    }
    for (const auto& part : parts[i]) draw_part(part, pc, band, part.temperature_c, 1.0, markers, marker_of[i], frame);
  }
}

}  // namespace kestrel::vision::detail
