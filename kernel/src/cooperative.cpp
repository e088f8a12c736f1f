// Station keeping behind a ground robot (see cooperative.hpp).
#include "kestrel/kernel/cooperative.hpp"

namespace kestrel::kernel {

namespace {

class FollowStation final : public ControlMode {
 public:
  FollowStation(const StationSource* src, const StationKeepingParams& p) : src_(src), p_(p) {}
  const char* name() const override { return "follow_station"; }
  ModeStatus update(const VehicleState& s, double, Setpoint& sp) override {
    if (!src_) return ModeStatus::kFailed;
    if (!hold_) hold_ = StationTarget{s.pos_ned_m, Eigen::Vector3d::Zero(), s.yaw_rad};
    const StationTarget st = src_->station().value_or(*hold_);
    Eigen::Vector3d corr = (st.pos_m - s.pos_ned_m) * p_.pos_gain_per_s;
    if (corr.norm() > p_.max_correction_mps) corr *= p_.max_correction_mps / corr.norm();
    sp.vel_ned_mps = st.vel_mps + corr;
    sp.yaw_rad = st.yaw_rad;
    return ModeStatus::kRunning;
  }

 private:
  const StationSource* src_;
  StationKeepingParams p_;
  std::optional<StationTarget> hold_;
};

}  // namespace

std::unique_ptr<ControlMode> make_follow_station(const StationSource* source, const StationKeepingParams& p) {
  return std::make_unique<FollowStation>(source, p);
}

}  // namespace kestrel::kernel
