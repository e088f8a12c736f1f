// The vehicle tracker (tracker.hpp): tracks on the ground, measured in whichever view sees them.
#include "kestrel/vision/tracker.hpp"

#include <algorithm>
#include <cmath>

#include "kestrel/gis/road_network.hpp"
#include "tracker_internal.hpp"

namespace kestrel::vision {
namespace {

struct Track {
  std::uint32_t id = 0;
  detail::GroundFilter filter;
  std::optional<cv::Vec3f> colour;  ///< the colour model (cone colour)
  int misses = 0;
  int hits = 0;   ///< consecutive frames measured
  int view = -1;  ///< the view that measured it last
  bool lost = false;
  double last_seen_s = 0;
  bool measured = false;  ///< in this frame
  cv::Point2d heading;    ///< unit vector of its last motion (kept while it stands; zero: never moved)
};

// One view's camera poses for this frame.
struct ViewPose {
  CameraPose thermal, colour;
};

}  // namespace

struct VehicleTracker::Impl {
  const gis::RoadNetwork* roads;
  gis::LocalFrame frame;
  TrackerConfig cfg;
  gis::FlatGround ground;
  std::vector<Track> tracks;
  std::uint32_t next_id = 1;
  TrackerStats stats;
  std::vector<ViewPose> poses;

  Impl(const gis::RoadNetwork* r, const gis::LatLonAlt& origin, TrackerConfig c)
      : roads(r), frame(origin), cfg(std::move(c)), ground(cfg.ground_alt_m + cfg.target_height_m) {}

  cv::Point2d enu_of(const gis::LatLonAlt& p) const {
    const gis::Enu e = frame.to_enu(p);
    return {e.e_m, e.n_m};
  }
  gis::LatLonAlt wgs_of(cv::Point2d en) const { return frame.to_geodetic(gis::Enu{en.x, en.y, 0}); }
  gis::LatLonAlt ground_at(cv::Point2d en) const {
    gis::LatLonAlt p = wgs_of(en);
    p.alt_m = cfg.ground_alt_m + cfg.target_height_m;
    return p;
  }

  void compute_poses(const std::vector<TrackerView>& views) {
    poses.clear();
    for (const auto& v : views) {
      ViewPose vp;
      vp.thermal = camera_pose(*v.thermal_camera, v.vehicle, v.ptu);
      if (v.colour_camera) vp.colour = camera_pose(*v.colour_camera, v.vehicle, v.ptu);
      poses.push_back(vp);
    }
  }

  // Pixels per metre on the ground around `en` in `cam` (from the projection of a 1 m step east).
  double px_per_m(const CameraModel& cam, const CameraPose& pose, cv::Point2d en) const {
    const auto a = world_to_pixel(cam, pose, ground_at(en));
    const auto b = world_to_pixel(cam, pose, ground_at(en + cv::Point2d(1, 0)));
    const auto c = world_to_pixel(cam, pose, ground_at(en + cv::Point2d(0, 1)));
    if (!a || !b || !c) return 0;
    return 0.5 * (cv::norm(*b - *a) + cv::norm(*c - *a));
  }

  std::optional<cv::Point2d> ground_of(const CameraModel& cam, const CameraPose& pose, cv::Point2d px) const {
    const auto g = geolocate(cam, pose, px, ground);
    if (!g) return std::nullopt;
    return enu_of(*g);
  }

  // The colour blob of the car whose warm spot is at ground `en`; `model` is the car's colour model
  // (nullopt: take it from the pixels there). Returns the blob when its area is car-sized and its centre
  // where this car's is; `paint` (when given) is set when a car-sized blob of the model's colour is there
  // at all (a dark car on dark asphalt joins the road: its centre is then not the car's).
  std::optional<detail::ColourBlob> colour_measure(const TrackerView& v, const ViewPose& vp, cv::Point2d en,
                                                   const std::optional<cv::Vec3f>& model, cv::Point2d heading = {},
                                                   bool* paint = nullptr) const {
    if (paint) *paint = false;
    if (!v.colour_camera || v.colour.empty()) return std::nullopt;
    const auto px = world_to_pixel(*v.colour_camera, vp.colour, ground_at(en));
    if (!px || !v.colour_camera->inside(*px)) return std::nullopt;
    const double k = px_per_m(*v.colour_camera, vp.colour, en);
    if (k <= 0) return std::nullopt;
    const std::optional<cv::Vec3f> m = model ? model : detail::patch_colour(v.colour, *px, std::max(1, static_cast<int>(0.4 * k)));
    if (!m) return std::nullopt;
    const int half = static_cast<int>(std::ceil(0.5 * cfg.colour_window_m * k));
    const cv::Rect window(static_cast<int>(std::lround(px->x)) - half, static_cast<int>(std::lround(px->y)) - half, 2 * half + 1,
                          2 * half + 1);
    auto blob = detail::colour_blob(v.colour, window, *px, *m, cfg.colour_min_threshold, cfg.colour_max_threshold, 2.5 * k,
                                    {cfg.car_max_length_m * k, cfg.car_max_width_m * k});
    if (!blob) return std::nullopt;
    const double area_m2 = blob->rect_area_px / (k * k);
    // At least a car's area of the model's colour: the paint may be this car's (larger: a car of the
    // road's colour, its paint joined with the asphalt).
    if (area_m2 < cfg.colour_min_area_m2) return std::nullopt;
    if (paint) *paint = true;
    if (area_m2 > cfg.colour_max_area_m2) return std::nullopt;
    // The paint of the car whose engine this is: its centre next to the warm spot, where the heading
    // puts the centre (a neighbour's paint a lane away, or paint joined with a neighbour's across a lane or
    // the gap to the car ahead, is not this car's centre).
    const auto centre = ground_of(*v.colour_camera, vp.colour, blob->centroid);
    if (!centre) return std::nullopt;
    if (heading == cv::Point2d() ? cv::norm(*centre - en) > cfg.colour_warm_max_m
                                 : cv::norm(*centre - (en - heading * cfg.thermal_lead_m)) > cfg.colour_centre_max_m)
      return std::nullopt;
    return blob;
  }

  // Geolocates the measurement (colour centre, else the warm spot moved back by the engine's lead).
  std::optional<TrackPoint> locate(const TrackerView& v, int view, const detail::WarmBlob& warm,
                                   const std::optional<detail::ColourBlob>& colour, cv::Point2d heading) const {
    std::optional<GeolocatedPoint> g;
    if (colour) g = geolocate_with_covariance(*v.colour_camera, v.vehicle, v.ptu, colour->centroid, ground, cfg.sigmas);
    else g = geolocate_with_covariance(*v.thermal_camera, v.vehicle, v.ptu, warm.centroid, ground, cfg.sigmas);
    if (!g) return std::nullopt;
    TrackPoint p;
    p.position = g->position;
    p.cov_ne_m2 = g->cov_ne_m2();
    p.view = view;
    p.thermal_px = warm.centroid;
    p.colour = colour.has_value();
    if (!colour && heading != cv::Point2d()) {
      const cv::Point2d en = enu_of(p.position) - heading * cfg.thermal_lead_m;
      const double alt = p.position.alt_m;
      p.position = wgs_of(en);
      p.position.alt_m = alt;
    }
    return p;
  }

  bool near_live(cv::Point2d en, double t, const Track* except) const {
    for (const auto& tr : tracks)
      if (&tr != except && !tr.lost && cv::norm(tr.filter.predict_at(t) - en) < cfg.min_separation_m) return true;
    return false;
  }

  // Measures one track; true when found. `extra_m` widens the gate (the re-identification pass: then
  // only a blob the track's colour model finds is taken).
  bool measure(Track& tr, double t, const std::vector<TrackerView>& views, std::vector<cv::Point2d>& claimed,
               std::vector<TrackPoint>& out, double extra_m = 0) {
    const cv::Point2d pred = tr.filter.predict_at(t);
    // The gate: the blob's own spread, the velocity's uncertainty over the prediction (large for a new
    // track) and the growth while unseen.
    const double sigma_v = std::sqrt(std::max(tr.filter.p[0][2], tr.filter.p[1][2]));
    const double gate_m = cfg.gate_m + 3 * sigma_v * std::max(0.0, t - tr.filter.t_s) +
                          cfg.gate_growth_mps * std::max(0.0, t - tr.last_seen_s - 0.1) + extra_m;
    // The views that see the prediction: the track's own view first while it is well inside, then by
    // the distance from the image centre; a view seeing the ground there much coarser than the sharpest
    // (an oblique one: a PTU turned towards a distant car) only after all the others.
    std::vector<std::pair<double, size_t>> order;
    std::vector<double> res;
    for (size_t vi = 0; vi < views.size(); ++vi) {
      const CameraModel& cam = *views[vi].thermal_camera;
      const auto px = world_to_pixel(cam, poses[vi].thermal, ground_at(pred));
      if (!px || !cam.inside(*px)) continue;
      const cv::Size s = cam.image_size();
      const double m = std::min({px->x, px->y, s.width - 1 - px->x, s.height - 1 - px->y});
      const double from_centre = std::hypot(px->x - 0.5 * (s.width - 1), px->y - 0.5 * (s.height - 1));
      order.emplace_back(static_cast<int>(vi) == tr.view && m >= cfg.view_margin_px ? -1.0 : from_centre, vi);
      res.push_back(px_per_m(cam, poses[vi].thermal, pred));
    }
    const double sharpest = res.empty() ? 0 : *std::max_element(res.begin(), res.end());
    for (size_t i = 0; i < order.size(); ++i)
      if (res[i] < cfg.coarse_view_ratio * sharpest) order[i].first += 1e6;
    std::sort(order.begin(), order.end());
    for (const auto& [rank, vi] : order) {
      const TrackerView& v = views[vi];
      const CameraModel& cam = *v.thermal_camera;
      const auto px = world_to_pixel(cam, poses[vi].thermal, ground_at(pred));
      const double k = px_per_m(cam, poses[vi].thermal, pred);
      if (k <= 0) continue;
      const cv::Size s = cam.image_size();
      const int half = static_cast<int>(std::ceil(std::max(0.5 * std::sqrt(cfg.window_fraction * s.area()), gate_m * k)));
      const cv::Rect window(static_cast<int>(std::lround(px->x)) - half, static_cast<int>(std::lround(px->y)) - half, 2 * half + 1,
                            2 * half + 1);
      // The extreme value over the window; its blobs only where a blob in the gate can be (the gate
      // plus a car's length around the prediction).
      const int reach = static_cast<int>(std::ceil((gate_m + 3) * k));
      const cv::Rect gate_box(static_cast<int>(std::lround(px->x)) - reach, static_cast<int>(std::lround(px->y)) - reach, 2 * reach + 1,
                              2 * reach + 1);
      const auto blobs = detail::window_blobs(v.thermal, window, cfg.min_contrast, cfg.blob_delta, gate_box);
      // Candidates in the gate, nearest first; the first whose colour agrees with the track's model.
      std::vector<std::pair<double, const detail::WarmBlob*>> cands;
      for (const auto& b : blobs) {
        const double area_m2 = b.area_px / (k * k);
        if (area_m2 < 0.3 * cfg.warm_min_area_m2 || area_m2 > 2 * cfg.warm_max_area_m2) continue;
        const auto g = ground_of(cam, poses[vi].thermal, b.centroid);
        if (!g) continue;
        bool taken = false;
        for (const auto& c : claimed) taken = taken || cv::norm(*g - c) < cfg.claim_m;
        const double d = cv::norm(*g - pred);
        // A blob nearer another live track's prediction is that track's car.
        for (const auto& o : tracks)
          taken = taken || (&o != &tr && !o.lost && cv::norm(*g - o.filter.predict_at(t)) < std::min(d, cfg.claim_m + 1.5));
        if (!taken && d < gate_m) cands.emplace_back(d, &b);
      }
      std::sort(cands.begin(), cands.end());
      const detail::WarmBlob* best = nullptr;
      std::optional<detail::ColourBlob> colour;
      std::optional<cv::Point2d> g;
      for (const auto& [d, b] : cands) {
        g = ground_of(cam, poses[vi].thermal, b->centroid);
        bool paint = false;
        colour = colour_measure(v, poses[vi], *g, tr.colour, tr.heading, &paint);
        // A car of another colour is not this one: with a colour model and a colour camera, the model
        // must find its paint there (where its centre is not the car's, the warm spot gives the position).
        if (tr.colour && v.colour_camera && !v.colour.empty() && !paint) continue;
        if (extra_m > 0 && !colour) continue;
        best = b;
        break;
      }
      if (!best) continue;
      auto p = locate(v, static_cast<int>(vi), *best, colour, tr.heading);
      if (!p) continue;
      claimed.push_back(*g);
      if (colour) {
        const float a = static_cast<float>(cfg.colour_model_rate);
        tr.colour = tr.colour ? (1 - a) * *tr.colour + a * colour->mean : colour->mean;
      }
      const cv::Point2d en = enu_of(p->position);
      tr.filter.update(t, en.x, en.y, cfg.position_sigma_m, cfg.accel_sigma_mps2);
      const cv::Point2d vel(tr.filter.v[0], tr.filter.v[1]);
      const double speed = cv::norm(vel), sigma_speed = std::sqrt(std::max(tr.filter.p[0][2], tr.filter.p[1][2]));
      if (speed > cfg.heading_min_speed_mps && sigma_speed < 0.3 * speed) tr.heading = vel * (1.0 / speed);
      if (tr.lost) ++stats.reacquired;
      tr.lost = false;
      ++tr.hits;
      tr.view = static_cast<int>(vi);
      tr.misses = 0;
      tr.last_seen_s = t;
      tr.measured = true;
      p->t_s = t;
      p->track_id = tr.id;
      out.push_back(*p);
      return true;
    }
    return false;
  }

  std::optional<std::uint32_t> start(const std::vector<TrackerView>& views, size_t vi, const detail::WarmBlob& b, double t,
                                     bool check, std::vector<cv::Point2d>& claimed, std::vector<TrackPoint>* out) {
    const TrackerView& v = views[vi];
    const CameraModel& cam = *v.thermal_camera;
    const auto g = ground_of(cam, poses[vi].thermal, b.centroid);
    if (!g) return std::nullopt;
    for (const auto& c : claimed)
      if (cv::norm(*g - c) < cfg.min_separation_m) return std::nullopt;
    bool paint = false;
    const auto colour = colour_measure(v, poses[vi], *g, std::nullopt, {}, &paint);
    if (check) {
      const double k = px_per_m(cam, poses[vi].thermal, *g);
      if (k <= 0) return std::nullopt;
      const double area_m2 = b.area_px / (k * k);
      if (area_m2 < cfg.warm_min_area_m2 || area_m2 > cfg.warm_max_area_m2) return std::nullopt;
      const gis::LatLonAlt w = wgs_of(*g);
      const cv::Point2d cam_en = enu_of(poses[vi].thermal.centre);
      const double range = std::hypot(cv::norm(*g - cam_en), poses[vi].thermal.centre.alt_m - cfg.ground_alt_m);
      if (range > cfg.max_range_m) return std::nullopt;
      if (roads) {
        const gis::Enu local = roads->to_local(w);
        const auto hit = roads->nearest_road(local, 30.0);
        if (!hit) return std::nullopt;
        const double half = 0.5 * roads->roads()[hit->road].width_m + cfg.road_margin_m;
        bool in_crossing = false;
        for (const auto& x : roads->crossings()) in_crossing = in_crossing || std::hypot(x.centre.e_m - local.e_m, x.centre.n_m - local.n_m) < 15;
        if (hit->distance_m > half && !in_crossing) return std::nullopt;
      }
      if (v.colour_camera && !v.colour.empty() && !paint) return std::nullopt;  // not homogeneous: not a car
    }
    auto p = locate(v, static_cast<int>(vi), b, colour, {0, 0});
    if (!p) return std::nullopt;
    const cv::Point2d en = enu_of(p->position);
    if (check && (near_live(en, t, nullptr) || near_live(*g, t, nullptr))) return std::nullopt;
    Track tr;
    tr.id = next_id++;
    tr.view = static_cast<int>(vi);
    tr.filter.init(t, en.x, en.y, cfg.position_sigma_m, 15.0);
    tr.colour = colour ? std::optional<cv::Vec3f>(colour->mean) : std::nullopt;
    tr.last_seen_s = t;
    claimed.push_back(*g);
    tracks.push_back(tr);
    ++stats.started;
    if (out) {
      p->t_s = t;
      p->track_id = tr.id;
      out->push_back(*p);
    }
    return tr.id;
  }

  void initialise(double t, const std::vector<TrackerView>& views, std::vector<cv::Point2d>& claimed, std::vector<TrackPoint>& out) {
    for (size_t vi = 0; vi < views.size(); ++vi) {
      if (!views[vi].start_tracks) continue;
      const cv::Mat& th = views[vi].thermal;
      const int level = std::min(254, static_cast<int>(cv::mean(th)[0]) + 2 * cfg.min_contrast);
      for (const auto& b : detail::frame_blobs(th, level)) {
        // A warm blob near a lost track's prediction is that track found again (measure() had its chance
        // with the track's own gate this frame): leave it.
        bool lost_near = false;
        const auto g = ground_of(*views[vi].thermal_camera, poses[vi].thermal, b.centroid);
        if (!g) continue;
        for (const auto& tr : tracks)
          lost_near = lost_near || (tr.lost && cv::norm(tr.filter.predict_at(t) - *g) < cfg.gate_m);
        if (!lost_near) start(views, vi, b, t, true, claimed, &out);
      }
    }
  }

  // Tracks closer than merge_m (less than a lane's width) are one car: the one measured in fewer
  // consecutive frames goes (the younger on a tie).
  void merge(double t) {
    for (size_t i = 0; i < tracks.size(); ++i)
      for (size_t j = i + 1; j < tracks.size(); ++j) {
        if (tracks[i].lost || tracks[j].lost) continue;
        // Measured in this frame (two tracks on two blobs apart: two cars, however near; one measured and
        // one missing: a car missed once, beside another): not one car.
        if (tracks[i].measured || tracks[j].measured) continue;
        if (cv::norm(tracks[i].filter.predict_at(t) - tracks[j].filter.predict_at(t)) < cfg.merge_m) {
          Track& gone = tracks[j].hits > tracks[i].hits ? tracks[i] : tracks[j];
          gone.lost = true;
          gone.last_seen_s = -1e9;  // dropped below
          ++stats.merged;
        }
      }
  }
};

VehicleTracker::VehicleTracker(const gis::RoadNetwork* roads, const gis::LatLonAlt& origin, TrackerConfig config)
    : impl_(std::make_unique<Impl>(roads, origin, std::move(config))) {}
VehicleTracker::~VehicleTracker() = default;
VehicleTracker::VehicleTracker(VehicleTracker&&) noexcept = default;
VehicleTracker& VehicleTracker::operator=(VehicleTracker&&) noexcept = default;

std::vector<TrackPoint> VehicleTracker::step(double t_s, const std::vector<TrackerView>& views) {
  Impl& m = *impl_;
  m.compute_poses(views);
  std::vector<TrackPoint> out;
  std::vector<cv::Point2d> claimed;
  // Live tracks first (oldest first), then lost ones: a live track keeps its car; then the tracks not
  // found with a colour model look further (before new tracks start on what they did not find).
  for (auto& tr : m.tracks) tr.measured = false;
  for (int pass = 0; pass < 3; ++pass)
    for (auto& tr : m.tracks) {
      if (tr.measured || (pass < 2 && tr.lost != (pass == 1)) || (pass == 2 && !tr.colour)) continue;
      if (m.measure(tr, t_s, views, claimed, out, pass == 2 ? m.cfg.reid_gate_m : 0) && pass == 2) ++m.stats.reidentified;
    }
  for (auto& tr : m.tracks) {
    if (tr.measured) continue;
    tr.hits = 0;
    if (!tr.lost && ++tr.misses >= m.cfg.max_misses) {
      tr.lost = true;
      ++m.stats.lost;
    }
  }
  if (m.cfg.init_every > 0 && m.stats.frames % static_cast<std::uint64_t>(m.cfg.init_every) == 0) m.initialise(t_s, views, claimed, out);
  m.merge(t_s);
  const auto before = m.tracks.size();
  std::erase_if(m.tracks, [&](const Track& tr) { return tr.lost && t_s - tr.last_seen_s > m.cfg.reacquire_s; });
  m.stats.dropped += before - m.tracks.size();
  ++m.stats.frames;
  return out;
}

std::optional<std::uint32_t> VehicleTracker::start_track(const std::vector<TrackerView>& views, int view, cv::Point2d px, double t_s) {
  Impl& m = *impl_;
  if (view < 0 || static_cast<size_t>(view) >= views.size()) return std::nullopt;
  m.compute_poses(views);
  const TrackerView& v = views[static_cast<size_t>(view)];
  const cv::Size s = v.thermal_camera->image_size();
  const int half = static_cast<int>(0.5 * std::sqrt(m.cfg.window_fraction * s.area()));
  const cv::Rect window(static_cast<int>(std::lround(px.x)) - half, static_cast<int>(std::lround(px.y)) - half, 2 * half + 1, 2 * half + 1);
  const auto blobs = detail::window_blobs(v.thermal, window, m.cfg.min_contrast, m.cfg.blob_delta);
  const detail::WarmBlob* best = nullptr;
  double best_d = 1e300;
  for (const auto& b : blobs)
    if (cv::norm(b.centroid - px) < best_d) best = &b, best_d = cv::norm(b.centroid - px);
  if (!best) return std::nullopt;
  std::vector<cv::Point2d> claimed;
  return m.start(views, static_cast<size_t>(view), *best, t_s, false, claimed, nullptr);
}

std::vector<VehicleTracker::Live> VehicleTracker::live() const {
  std::vector<Live> out;
  for (const auto& tr : impl_->tracks)
    if (!tr.lost) out.push_back({tr.id, impl_->wgs_of({tr.filter.x[0], tr.filter.x[1]}), tr.filter.v[0], tr.filter.v[1]});
  return out;
}

std::optional<gis::LatLonAlt> VehicleTracker::position_of(std::uint32_t id) const {
  for (const auto& tr : impl_->tracks)
    if (tr.id == id) return impl_->wgs_of({tr.filter.x[0], tr.filter.x[1]});
  return std::nullopt;
}

const TrackerStats& VehicleTracker::stats() const { return impl_->stats; }
const TrackerConfig& VehicleTracker::config() const { return impl_->cfg; }

}  // namespace kestrel::vision
