// Saliency map building (Algorithm 1, eq. 2.18): association by merge radius, T_frame from the
// footprint, T_body from detections, confirmation events, GeoJSON output and map merging.
#include "kestrel/vision/saliency.hpp"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "kestrel/core/atomic_file.hpp"
#include "kestrel/vision/geolocation.hpp"

namespace kestrel::vision {

namespace {

using Pt = std::pair<double, double>;  // (east, north)

/// Crossing-number point-in-polygon test.
bool inside(const std::vector<Pt>& poly, double e, double n) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& [ae, an] = poly[i];
    const auto& [be, bn] = poly[j];
    if ((an > n) != (bn > n) && e < (be - ae) * (n - an) / (bn - an) + ae) in = !in;
  }
  return in;
}

nlohmann::json body_properties(const Body& b) {
  return {{"id", b.id},
          {"class", b.class_name},
          {"certainty", b.certainty()},
          {"is_body", b.confirmed},
          {"t_frame_s", b.t_frame_s},
          {"t_body_s", b.t_body_s},
          {"observations", b.observations},
          {"mean_score", b.observations > 0 ? b.score_sum / b.observations : 0.0},
          {"first_seen_t", b.first_seen_t_s},
          {"last_seen_t", b.last_seen_t_s}};
}

}  // namespace

std::string SaliencyEvent::json() const {
  nlohmann::json j = {{"event", kind == Kind::Confirmed ? "body_confirmed" : "body_withdrawn"},
                      {"t", t_s},
                      {"id", body.id},
                      {"class", body.class_name},
                      {"lat", body.position.lat_deg},
                      {"lon", body.position.lon_deg},
                      {"certainty", body.certainty()}};
  return j.dump();
}

SaliencyMap::SaliencyMap(SaliencyConfig config) : config_(config), frame_(config.origin) {}

Body* SaliencyMap::nearest(const std::string& cls, double e, double n) {
  Body* best = nullptr;
  double best_d2 = config_.merge_radius_m * config_.merge_radius_m;
  for (auto& b : bodies_) {
    if (b.class_name != cls) continue;
    const double d2 = (b.e_m - e) * (b.e_m - e) + (b.n_m - n) * (b.n_m - n);
    if (d2 <= best_d2) {
      best_d2 = d2;
      best = &b;
    }
  }
  return best;
}

void SaliencyMap::refresh(Body& b, double t_s) {
  const bool now = b.certainty() >= config_.threshold && b.t_frame_s >= config_.min_observation_s;
  if (now == b.confirmed) return;
  b.confirmed = now;
  SaliencyEvent ev{now ? SaliencyEvent::Kind::Confirmed : SaliencyEvent::Kind::Withdrawn, t_s, b};
  events_.push_back(ev);
  if (callback_) callback_(ev);
}

void SaliencyMap::update(const SaliencyFrame& f) {
  ++stamp_;
  if (stamp_ == 0) {  // wrapped: clear the stamps
    std::fill(seen_.begin(), seen_.end(), 0u);
    stamp_ = 1;
  }
  const double dt = std::isfinite(f.dt_s) && f.dt_s > 0 ? f.dt_s : 0;
  const size_t old_bodies = bodies_.size();
  for (const auto& o : f.observations) {
    if (!gis::is_valid(o.position)) continue;
    const auto p = frame_.to_enu(o.position);
    if (!std::isfinite(p.e_m) || !std::isfinite(p.n_m)) continue;
    Body* b = nearest(o.class_name, p.e_m, p.n_m);
    if (b == nullptr) {
      Body nb;
      nb.id = next_id_++;
      nb.class_name = o.class_name;
      nb.first_seen_t_s = f.t_s;
      bodies_.push_back(nb);
      seen_.push_back(0);
      b = &bodies_.back();
    }
    // Running mean of the observations' positions (thesis: "an average of the observations").
    b->observations += 1;
    b->score_sum += std::isfinite(o.score) ? o.score : 0;
    b->e_m += (p.e_m - b->e_m) / b->observations;
    b->n_m += (p.n_m - b->n_m) / b->observations;
    b->last_seen_t_s = f.t_s;
    seen_[static_cast<size_t>(b - bodies_.data())] = stamp_;
  }
  // New bodies: the earlier frames that had their place in view count towards T_frame.
  for (size_t i = old_bodies; i < bodies_.size(); ++i) {
    Body& b = bodies_[i];
    for (const auto& h : history_)
      if (b.e_m >= h.emin && b.e_m <= h.emax && b.n_m >= h.nmin && b.n_m <= h.nmax && inside(h.poly, b.e_m, b.n_m))
        b.t_frame_s += h.dt_s;
  }
  std::vector<Pt> poly;
  double emin = std::numeric_limits<double>::infinity(), emax = -emin, nmin = emin, nmax = -emin;
  for (const auto& q : f.footprint) {
    const auto p = frame_.to_enu(q);
    if (!std::isfinite(p.e_m) || !std::isfinite(p.n_m)) continue;
    poly.emplace_back(p.e_m, p.n_m);
    emin = std::min(emin, p.e_m);
    emax = std::max(emax, p.e_m);
    nmin = std::min(nmin, p.n_m);
    nmax = std::max(nmax, p.n_m);
  }
  if (config_.history_s > 0 && poly.size() >= 3 && dt > 0) {
    history_.push_back({f.t_s, dt, emin, emax, nmin, nmax, poly});
    while (!history_.empty() && history_.front().t_s < f.t_s - config_.history_s) history_.pop_front();
  }
  for (size_t i = 0; i < bodies_.size(); ++i) {
    Body& b = bodies_[i];
    const bool detected = seen_[i] == stamp_;
    const bool in_view = detected || (poly.size() >= 3 && b.e_m >= emin && b.e_m <= emax && b.n_m >= nmin &&
                                      b.n_m <= nmax && inside(poly, b.e_m, b.n_m));
    if (!in_view) continue;
    b.t_frame_s += dt;
    if (detected) {
      b.t_body_s += dt;
      b.position = frame_.to_geodetic(gis::Enu{b.e_m, b.n_m, 0});
      b.position.alt_m = config_.origin.alt_m;
    }
    refresh(b, f.t_s);
  }
}

void SaliencyMap::merge(const SaliencyMap& other, double t_s) {
  for (const Body& ob : other.bodies_) {
    auto p = frame_.to_enu(ob.position);
    Body* b = nearest(ob.class_name, p.e_m, p.n_m);
    if (b == nullptr) {
      Body nb = ob;
      nb.id = next_id_++;
      nb.e_m = p.e_m;
      nb.n_m = p.n_m;
      nb.confirmed = false;
      bodies_.push_back(nb);
      seen_.push_back(0);
      refresh(bodies_.back(), t_s);
      continue;
    }
    const double w = b->observations + ob.observations;
    if (w > 0) {
      b->e_m = (b->e_m * b->observations + p.e_m * ob.observations) / w;
      b->n_m = (b->n_m * b->observations + p.n_m * ob.observations) / w;
    }
    b->observations += ob.observations;
    b->score_sum += ob.score_sum;
    b->t_frame_s += ob.t_frame_s;
    b->t_body_s += ob.t_body_s;
    b->first_seen_t_s = std::min(b->first_seen_t_s, ob.first_seen_t_s);
    b->last_seen_t_s = std::max(b->last_seen_t_s, ob.last_seen_t_s);
    b->position = frame_.to_geodetic(gis::Enu{b->e_m, b->n_m, 0});
    b->position.alt_m = config_.origin.alt_m;
    refresh(*b, t_s);
  }
}

std::vector<SaliencyEvent> SaliencyMap::take_events() {
  std::vector<SaliencyEvent> out;
  out.swap(events_);
  return out;
}

std::string SaliencyMap::geojson() const {
  nlohmann::json features = nlohmann::json::array();
  for (const auto& b : bodies_) {
    features.push_back({{"type", "Feature"},
                        {"geometry", {{"type", "Point"}, {"coordinates", {b.position.lon_deg, b.position.lat_deg}}}},
                        {"properties", body_properties(b)}});
  }
  nlohmann::json fc = {{"type", "FeatureCollection"}, {"features", features}};
  return fc.dump(1) + "\n";
}

void SaliencyMap::write_geojson(const std::string& path) const { core::write_file_atomic(path, geojson()); }

std::vector<gis::LatLonAlt> camera_footprint(const CameraModel& cam, const CameraPose& pose, const gis::GroundModel& ground,
                                             int per_side, double max_range_m) {
  const double w = cam.image_size().width - 1, h = cam.image_size().height - 1;
  std::vector<cv::Point2d> border;
  per_side = std::max(1, per_side);
  for (int i = 0; i < per_side; ++i) border.push_back({w * i / per_side, 0});
  for (int i = 0; i < per_side; ++i) border.push_back({w, h * i / per_side});
  for (int i = 0; i < per_side; ++i) border.push_back({w - w * i / per_side, h});
  for (int i = 0; i < per_side; ++i) border.push_back({0, h - h * i / per_side});
  std::vector<gis::LatLonAlt> out;
  const gis::LocalFrame at(pose.centre);
  for (const auto& px : border) {
    auto p = geolocate(cam, pose, px, ground, max_range_m);
    if (!p) {
      const cv::Vec3d d = ray_ned(cam, pose, px);
      const double hn = std::hypot(d[0], d[1]);
      if (!(hn > 1e-9)) continue;
      p = at.to_geodetic(gis::Ned{d[0] / hn * max_range_m, d[1] / hn * max_range_m, 0});
    }
    out.push_back(*p);
  }
  return out;
}

SaliencyFrame make_saliency_frame(const CameraModel& cam, const CameraPose& pose, const gis::GroundModel& ground,
                                  std::span<const PixelDetection> detections, double t_s, double dt_s) {
  SaliencyFrame f;
  f.t_s = t_s;
  f.dt_s = dt_s;
  f.footprint = camera_footprint(cam, pose, ground);
  for (const auto& d : detections) {
    auto p = geolocate(cam, pose, {d.u_px, d.v_px}, ground);
    if (p) f.observations.push_back({*p, d.class_name, d.score});
  }
  return f;
}

}  // namespace kestrel::vision
