// The tracker against the simulation's truth (traffic_mission_internal.hpp): each tracked position is
// the nearest vehicle's (within the gate); its error, the vehicle's identity changes and the coverage.
#include <cmath>
#include <set>

#include "traffic_mission_internal.hpp"

namespace kestrel::tasks::detail {
namespace {

bool inside(const std::vector<std::pair<double, double>>& poly, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto [xi, yi] = poly[i];
    const auto [xj, yj] = poly[j];
    if ((yi > y) != (yj > y) && x < xi + (y - yi) * (xj - xi) / (yj - yi)) in = !in;
  }
  return in;
}

}  // namespace

TruthScorer::TruthScorer(const gis::LocalFrame& frame, const Area& area, double gate_m) : frame_(frame), gate_m_(gate_m) {
  for (const auto& v : area.vertices) {
    const gis::Enu e = frame.to_enu(v);
    area_en_.emplace_back(e.e_m, e.n_m);
  }
}

void TruthScorer::frame(double, const std::vector<vision::VehicleState>& vehicles, const std::vector<vision::TrackPoint>& points,
                        double dt) {
  std::vector<std::pair<double, double>> en;
  for (const auto& v : vehicles) {
    const gis::Enu e = frame_.to_enu({v.lat_deg, v.lon_deg, frame_.origin().alt_m});
    en.emplace_back(e.e_m, e.n_m);
  }
  std::set<size_t> seen;
  for (const auto& p : points) {
    ++r_.positions;
    const gis::Enu e = frame_.to_enu(p.position);
    size_t best = en.size();
    double best_d = gate_m_;
    for (size_t i = 0; i < en.size(); ++i) {
      const double d = std::hypot(en[i].first - e.e_m, en[i].second - e.n_m);
      if (d < best_d) best = i, best_d = d;
    }
    if (best == en.size()) continue;
    ++r_.matched;
    sum2_ += best_d * best_d;
    r_.max_m = std::max(r_.max_m, best_d);
    const std::string& id = vehicles[best].id;
    ++votes_[p.track_id][id];
    auto [it, fresh] = last_track_.try_emplace(id, p.track_id);
    if (!fresh && it->second != p.track_id) {
      ++r_.identity_switches;
      it->second = p.track_id;
    }
    seen.insert(best);
  }
  for (size_t i = 0; i < en.size(); ++i)
    if (inside(area_en_, en[i].first, en[i].second)) {
      ++inside_frames_;
      r_.vehicle_minutes += dt / 60.0;
      if (seen.count(i)) ++inside_seen_;
    }
}

TrackerTruth TruthScorer::result() const {
  TrackerTruth r = r_;
  r.rms_m = r.matched ? std::sqrt(sum2_ / static_cast<double>(r.matched)) : 0;
  r.seen_fraction = inside_frames_ ? static_cast<double>(inside_seen_) / static_cast<double>(inside_frames_) : 0;
  for (const auto& [track, votes] : votes_) {
    std::string best;
    int n = -1;
    for (const auto& [v, k] : votes)
      if (k > n) best = v, n = k;
    r.track_vehicle[std::to_string(track)] = best;
  }
  return r;
}

}  // namespace kestrel::tasks::detail
