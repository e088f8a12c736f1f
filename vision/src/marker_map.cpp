// The marker map: online construction (eq. 3.3-3.6), camera location in the map, and the bundle
// adjustment that makes the map globally consistent (Levenberg-Marquardt with Eigen; the file
// format lives in marker_map_io.cpp).
#include "kestrel/vision/marker_map.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

namespace kestrel::vision {

namespace {

struct Pose {
  cv::Matx33d r = cv::Matx33d::eye();
  cv::Vec3d t{0, 0, 0};
};

Pose from_rt(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  Pose p;
  cv::Rodrigues(rvec, p.r);
  p.t = tvec;
  return p;
}

cv::Vec3d rvec_of(const cv::Matx33d& r) {
  cv::Vec3d v;
  cv::Rodrigues(r, v);
  return v;
}

Pose inverse(const Pose& p) { return {p.r.t(), -(p.r.t() * p.t)}; }
Pose compose(const Pose& a, const Pose& b) { return {a.r * b.r, a.r * b.t + a.t}; }

// exp of a rotation vector (Rodrigues' formula), for the small steps of the optimiser.
cv::Matx33d exp_so3(const cv::Vec3d& w) {
  const double th = cv::norm(w);
  const cv::Matx33d k(0, -w[2], w[1], w[2], 0, -w[0], -w[1], w[0], 0);
  if (th < 1e-12) return cv::Matx33d::eye() + k;
  return cv::Matx33d::eye() + k * (std::sin(th) / th) + k * k * ((1 - std::cos(th)) / (th * th));
}

// Left perturbation: R <- exp(d[0..2]) R, t <- t + d[3..5].
Pose perturb(const Pose& p, const double* d) {
  return {exp_so3({d[0], d[1], d[2]}) * p.r, p.t + cv::Vec3d(d[3], d[4], d[5])};
}

std::array<cv::Vec3d, 4> local_corners(double size_m) {
  const double h = size_m / 2;
  return {cv::Vec3d(-h, h, 0), cv::Vec3d(h, h, 0), cv::Vec3d(h, -h, 0), cv::Vec3d(-h, -h, 0)};
}

}  // namespace

std::array<cv::Vec3d, 4> MapMarker::corners() const {
  const Pose p = from_rt(rvec, tvec);
  auto c = local_corners(size_m);
  for (auto& q : c) q = p.r * q + p.t;
  return c;
}

cv::Vec3d MapCameraPose::position() const {
  const Pose p = inverse(from_rt(rvec, tvec));
  return p.t;
}

MarkerMap::MarkerMap(std::string dictionary, double size_m, Options options)
    : dictionary_(std::move(dictionary)), size_m_(size_m), opt_(options) {
  if (!(size_m_ > 0)) throw std::invalid_argument("MarkerMap: the marker size must be positive");
}

void MarkerMap::set_marker(const MapMarker& m) {
  if (markers_.empty()) origin_id_ = m.id;
  markers_[m.id] = m;
}

std::optional<MapCameraPose> MarkerMap::locate(const std::vector<MarkerObservation>& obs, const CameraModel& camera) const {
  std::vector<MarkerObservation> known;
  for (const auto& o : obs)
    if (markers_.count(o.id)) known.push_back(o);
  const MarkerObservation* first = choose_marker(known, MarkerChoice::BestConditioned);
  if (!first) return std::nullopt;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const auto& o : known) {
    const auto c = markers_.at(o.id).corners();
    for (size_t k = 0; k < 4; ++k) {
      obj.emplace_back(c[k]);
      img.emplace_back(o.corners[k]);
    }
  }
  const cv::Mat dist = camera.distortion().empty() ? cv::Mat() : cv::Mat(camera.distortion(), true);
  const MapMarker& m = markers_.at(first->id);
  std::optional<MapCameraPose> best;
  // Eq. 3.5-3.6 from the chosen marker (both of its IPPE solutions when ambiguous), then every corner.
  for (const MarkerPose* mp : {&first->best, &first->alternative}) {
    if (mp == &first->alternative && !first->ambiguous) break;
    const Pose cam = compose(from_rt(mp->rvec, mp->tvec), inverse(from_rt(m.rvec, m.tvec)));
    cv::Mat rvec(rvec_of(cam.r)), tvec(cam.t);
    if (obj.size() > 4) cv::solvePnPRefineLM(obj, img, camera.camera_matrix(), dist, rvec, tvec);
    std::vector<cv::Point2d> proj;
    cv::projectPoints(obj, rvec, tvec, camera.camera_matrix(), dist, proj);
    double s = 0;
    for (size_t i = 0; i < img.size(); ++i) s += std::pow(cv::norm(proj[i] - img[i]), 2);
    MapCameraPose p;
    p.rvec = cv::Vec3d(rvec.ptr<double>());
    p.tvec = cv::Vec3d(tvec.ptr<double>());
    p.reprojection_px = std::sqrt(s / static_cast<double>(img.size()));
    p.markers_used = static_cast<int>(known.size());
    if (!best || p.reprojection_px < best->reprojection_px) best = p;
  }
  return best;
}

std::optional<MapCameraPose> MarkerMap::add_frame(const std::vector<MarkerObservation>& obs, const CameraModel& camera) {
  if (obs.empty()) return std::nullopt;
  if (markers_.empty()) {
    const MarkerObservation* o = choose_marker(obs, MarkerChoice::BestConditioned);
    if (opt_.skip_ambiguous && o->ambiguous) return std::nullopt;  // the origin needs a sure pose
    set_marker(MapMarker{o->id, size_m_, {0, 0, 0}, {0, 0, 0}});
  }
  const auto pose = locate(obs, camera);
  if (!pose) return std::nullopt;
  const Pose map_from_cam = inverse(from_rt(pose->rvec, pose->tvec));
  for (const auto& o : obs) {
    if (markers_.count(o.id)) continue;
    if (opt_.skip_ambiguous && o.ambiguous) continue;  // placed from a later, surer view
    const Pose m = compose(map_from_cam, from_rt(o.best.rvec, o.best.tvec));
    markers_[o.id] = MapMarker{o.id, size_m_, rvec_of(m.r), m.t};
  }
  Frame f;
  f.rvec = pose->rvec;
  f.tvec = pose->tvec;
  f.fx = camera.camera_matrix()(0, 0);
  for (const auto& o : obs) {
    if (!markers_.count(o.id)) continue;
    std::array<cv::Point2d, 4> n;
    for (size_t k = 0; k < 4; ++k) n[k] = camera.undistort(cv::Point2d(o.corners[k]));
    f.corners.emplace_back(o.id, n);
  }
  if (f.corners.size() >= 2) frames_.push_back(std::move(f));
  return pose;
}

MarkerMap::Report MarkerMap::optimise() {
  Report rep;
  // The frames kept, thinned evenly to max_frames.
  std::vector<Frame*> frames;
  const size_t n_all = frames_.size();
  const size_t n_keep = std::min(n_all, static_cast<size_t>(std::max(opt_.max_frames, 1)));
  for (size_t i = 0; i < n_keep; ++i) frames.push_back(&frames_[i * n_all / n_keep]);
  std::map<int, int> index;  // marker id -> parameter block (the origin has none)
  std::vector<int> ids;
  for (const auto& [id, m] : markers_)
    if (id != origin_id_) {
      index[id] = static_cast<int>(ids.size());
      ids.push_back(id);
    }
  const int nm = static_cast<int>(ids.size()), nf = static_cast<int>(frames.size());
  rep.frames = nf;
  rep.markers = static_cast<int>(markers_.size());
  if (nf == 0 || nm == 0) return rep;
  std::vector<Pose> mp(static_cast<size_t>(nm)), fp(static_cast<size_t>(nf));
  for (int i = 0; i < nm; ++i) mp[static_cast<size_t>(i)] = from_rt(markers_.at(ids[static_cast<size_t>(i)]).rvec, markers_.at(ids[static_cast<size_t>(i)]).tvec);
  for (int i = 0; i < nf; ++i) fp[static_cast<size_t>(i)] = from_rt(frames[static_cast<size_t>(i)]->rvec, frames[static_cast<size_t>(i)]->tvec);
  const auto lc = local_corners(size_m_);
  const Pose identity;

  // The 8 residuals (pixels) of one marker seen in one frame.
  auto residual = [&](const Pose& f, const Pose& m, const std::array<cv::Point2d, 4>& obs, double fx, double* r) {
    for (size_t k = 0; k < 4; ++k) {
      const cv::Vec3d pc = f.r * (m.r * lc[k] + m.t) + f.t;
      const double z = std::max(pc[2], 1e-6);
      r[2 * k] = fx * (pc[0] / z - obs[k].x);
      r[2 * k + 1] = fx * (pc[1] / z - obs[k].y);
    }
  };
  auto huber = [&](double ex, double ey) {
    const double e = std::hypot(ex, ey);
    return e <= opt_.huber_px ? 1.0 : opt_.huber_px / e;
  };
  auto cost = [&](const std::vector<Pose>& m, const std::vector<Pose>& f, double* rms) {
    double c = 0, s = 0;
    int n = 0;
    for (int fi = 0; fi < nf; ++fi) {
      const Frame& fr = *frames[static_cast<size_t>(fi)];
      for (const auto& [id, obs] : fr.corners) {
        const Pose& mk = id == origin_id_ ? identity : m[static_cast<size_t>(index.at(id))];
        double r[8];
        residual(f[static_cast<size_t>(fi)], mk, obs, fr.fx, r);
        for (int k = 0; k < 4; ++k) {
          const double e = std::hypot(r[2 * k], r[2 * k + 1]);
          c += e <= opt_.huber_px ? e * e : 2 * opt_.huber_px * e - opt_.huber_px * opt_.huber_px;
          s += e * e;
          ++n;
        }
      }
    }
    if (rms) *rms = std::sqrt(s / std::max(n, 1));
    return c;
  };

  const int np = 6 * (nm + nf);
  double current = cost(mp, fp, &rep.initial_rms_px);
  rep.final_rms_px = rep.initial_rms_px;
  double lambda = 1e-3;
  Eigen::MatrixXd h(np, np);
  Eigen::VectorXd g(np);
  bool converged = false;
  for (int it = 0; it < opt_.max_iterations && !converged; ++it) {
    h.setZero();
    g.setZero();
    rep.residuals = 0;
    for (int fi = 0; fi < nf; ++fi) {
      const Frame& fr = *frames[static_cast<size_t>(fi)];
      const Pose& fpose = fp[static_cast<size_t>(fi)];
      for (const auto& [id, obs] : fr.corners) {
        const bool origin = id == origin_id_;
        const int mi = origin ? -1 : index.at(id);
        const Pose& mk = origin ? identity : mp[static_cast<size_t>(mi)];
        double r0[8];
        residual(fpose, mk, obs, fr.fx, r0);
        // Numeric Jacobian: 6 frame parameters, then 6 marker parameters.
        Eigen::Matrix<double, 8, 12> j = Eigen::Matrix<double, 8, 12>::Zero();
        const int nb = origin ? 6 : 12;
        for (int p = 0; p < nb; ++p) {
          double d[6] = {0, 0, 0, 0, 0, 0};
          const double eps = 1e-7;
          d[p % 6] = eps;
          double r1[8];
          if (p < 6) residual(perturb(fpose, d), mk, obs, fr.fx, r1);
          else residual(fpose, perturb(mk, d), obs, fr.fx, r1);
          for (int k = 0; k < 8; ++k) j(k, p) = (r1[k] - r0[k]) / eps;
        }
        Eigen::Matrix<double, 8, 1> r = Eigen::Map<Eigen::Matrix<double, 8, 1>>(r0);
        for (int k = 0; k < 4; ++k) {
          const double w = huber(r0[2 * k], r0[2 * k + 1]);
          j.row(2 * k) *= std::sqrt(w);
          j.row(2 * k + 1) *= std::sqrt(w);
          r.segment<2>(2 * k) *= std::sqrt(w);
        }
        rep.residuals += 8;
        const int fo = 6 * (nm + fi), mo = 6 * mi;
        const auto jf = j.leftCols<6>();
        h.block<6, 6>(fo, fo) += jf.transpose() * jf;
        g.segment<6>(fo) += jf.transpose() * r;
        if (!origin) {
          const auto jm = j.rightCols<6>();
          h.block<6, 6>(mo, mo) += jm.transpose() * jm;
          h.block<6, 6>(mo, fo) += jm.transpose() * jf;
          h.block<6, 6>(fo, mo) += jf.transpose() * jm;
          g.segment<6>(mo) += jm.transpose() * r;
        }
      }
    }
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd a = h;
      a.diagonal() += lambda * (h.diagonal().array() + 1e-9).matrix();
      const Eigen::VectorXd step = a.ldlt().solve(-g);
      if (!step.allFinite()) break;
      std::vector<Pose> m2 = mp, f2 = fp;
      for (int i = 0; i < nm; ++i) m2[static_cast<size_t>(i)] = perturb(mp[static_cast<size_t>(i)], step.data() + 6 * i);
      for (int i = 0; i < nf; ++i) f2[static_cast<size_t>(i)] = perturb(fp[static_cast<size_t>(i)], step.data() + 6 * (nm + i));
      double rms = 0;
      const double c2 = cost(m2, f2, &rms);
      if (c2 < current) {
        const double rel = (current - c2) / std::max(current, 1e-30);
        mp = std::move(m2);
        fp = std::move(f2);
        current = c2;
        rep.final_rms_px = rms;
        lambda = std::max(lambda / 3, 1e-9);
        improved = true;
        converged = rel < opt_.tolerance;
      } else {
        lambda *= 5;
      }
    }
    rep.iterations = it + 1;
    if (!improved) break;
  }
  for (int i = 0; i < nm; ++i) {
    MapMarker& m = markers_.at(ids[static_cast<size_t>(i)]);
    m.rvec = rvec_of(mp[static_cast<size_t>(i)].r);
    m.tvec = mp[static_cast<size_t>(i)].t;
  }
  for (int i = 0; i < nf; ++i) {
    Frame* fr = frames[static_cast<size_t>(i)];
    fr->rvec = rvec_of(fp[static_cast<size_t>(i)].r);
    fr->tvec = fp[static_cast<size_t>(i)].t;
  }
  return rep;
}

}  // namespace kestrel::vision
