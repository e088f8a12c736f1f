// PNG rendering of a road network with OpenCV (see render.hpp).
#include "kestrel/gis/render.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include "kestrel/core/atomic_file.hpp"

namespace kestrel::gis {

namespace {
cv::Scalar class_colour(const std::string& c) {  // BGR
  if (c.starts_with("motorway")) return {60, 60, 200};
  if (c.starts_with("trunk")) return {40, 110, 230};
  if (c.starts_with("primary")) return {60, 160, 250};
  if (c.starts_with("secondary")) return {90, 210, 250};
  if (c.starts_with("tertiary")) return {150, 235, 255};
  if (c == "service" || c == "track") return {200, 200, 200};
  return {235, 235, 235};
}
}  // namespace

void render_png(const RoadNetwork& net, const std::string& path, const RenderOptions& opt) {
  if (net.roads().empty()) throw GisError(path + ": nothing to render (network has no roads)");
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& r : net.roads())
    for (const auto& p : r.geometry) {
      x0 = std::min(x0, p.e_m); x1 = std::max(x1, p.e_m);
      y0 = std::min(y0, p.n_m); y1 = std::max(y1, p.n_m);
    }
  const double margin = 20;
  x0 -= margin; y0 -= margin; x1 += margin; y1 += margin;
  const int size = std::clamp(opt.size_px, 200, 12000);
  const double scale = size / std::max(x1 - x0, y1 - y0);
  const int w = std::max(1, static_cast<int>((x1 - x0) * scale)), h = std::max(1, static_cast<int>((y1 - y0) * scale));
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(70, 70, 70));
  auto px = [&](const Enu& p) {
    return cv::Point(static_cast<int>(std::lround((p.e_m - x0) * scale)), static_cast<int>(std::lround((y1 - p.n_m) * scale)));
  };
  // crossings underneath, so roads show through
  cv::Mat overlay = img.clone();
  for (const auto& c : net.crossings()) {
    std::vector<cv::Point> poly;
    for (const auto& p : c.polygon) poly.push_back(px(p));
    if (poly.size() >= 3) cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(40, 40, 220), cv::LINE_AA);
  }
  // roads (widest first)
  std::vector<std::uint32_t> order(net.roads().size());
  for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return net.roads()[a].width_m > net.roads()[b].width_m; });
  for (auto i : order) {
    const Road& r = net.roads()[i];
    std::vector<cv::Point> pts;
    for (const auto& p : r.geometry) pts.push_back(px(p));
    const int th = std::max(1, static_cast<int>(std::lround(r.width_m * scale)));
    cv::polylines(img, pts, false, class_colour(r.road_class), th, cv::LINE_AA);
  }
  cv::addWeighted(overlay, 0.0, img, 1.0, 0, overlay);  // keep overlay size/type
  // blend crossings on top with transparency
  cv::Mat cross_layer = img.clone();
  for (const auto& c : net.crossings()) {
    std::vector<cv::Point> poly;
    for (const auto& p : c.polygon) poly.push_back(px(p));
    if (poly.size() >= 3) cv::fillPoly(cross_layer, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(40, 40, 230), cv::LINE_AA);
  }
  cv::addWeighted(cross_layer, 0.55, img, 0.45, 0, img);
  for (const auto& c : net.crossings()) {
    std::vector<cv::Point> poly;
    for (const auto& p : c.polygon) poly.push_back(px(p));
    if (poly.size() >= 3) cv::polylines(img, poly, true, cv::Scalar(0, 0, 160), 1, cv::LINE_AA);
    if (opt.label_crossings) cv::putText(img, c.id, px(c.centre), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(255, 255, 255), 1);
  }
  // centre lines and one-way arrows
  for (const auto& r : net.roads()) {
    std::vector<cv::Point> pts;
    for (const auto& p : r.geometry) pts.push_back(px(p));
    cv::polylines(img, pts, false, cv::Scalar(110, 110, 110), 1, cv::LINE_AA);
    if (!r.oneway() || r.length_m < 15) continue;
    const bool fwd = r.allows(Direction::forward);
    for (double s = 10; s < r.length_m - 5; s += 40) {
      Enu a = net.point_at(static_cast<std::uint32_t>(&r - net.roads().data()), s);
      Enu b = net.point_at(static_cast<std::uint32_t>(&r - net.roads().data()), s + (fwd ? 6 : -6));
      cv::arrowedLine(img, px(a), px(b), cv::Scalar(30, 30, 30), 1, cv::LINE_AA, 0, 0.5);
    }
  }
  // legend
  const int fh = 14;
  cv::rectangle(img, cv::Rect(8, 8, 330, 5 * fh + 12), cv::Scalar(40, 40, 40), cv::FILLED);
  char buf[200];
  std::snprintf(buf, sizeof buf, "%zu roads, %zu crossings (red), %.1f km", net.roads().size(), net.crossings().size(), net.length_km());
  cv::putText(img, buf, {14, 8 + fh}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  const char* names[] = {"primary", "secondary", "tertiary", "residential/other"};
  const char* keys[] = {"primary", "secondary", "tertiary", "residential"};
  for (int i = 0; i < 4; ++i) {
    cv::line(img, {16, 8 + (i + 2) * fh - 4}, {46, 8 + (i + 2) * fh - 4}, class_colour(keys[i]), 5);
    cv::putText(img, names[i], {54, 8 + (i + 2) * fh}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  std::snprintf(buf, sizeof buf, "100 m");
  const int bar = static_cast<int>(100 * scale);
  cv::line(img, {w - bar - 20, h - 20}, {w - 20, h - 20}, cv::Scalar(255, 255, 255), 2);
  cv::putText(img, buf, {w - bar - 20, h - 26}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  // Encoded in memory, then written complete-or-absent (a killed run leaves no truncated PNG).
  std::vector<unsigned char> png;
  try {
    if (!cv::imencode(".png", img, png)) throw GisError(path + ": cannot encode PNG");
  } catch (const cv::Exception& e) {
    throw GisError(path + ": cannot encode PNG: " + e.what());
  }
  try {
    core::write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  } catch (const std::runtime_error& e) {
    throw GisError(path + ": cannot write PNG: " + e.what());
  }
}

}  // namespace kestrel::gis
