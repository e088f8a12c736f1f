// The MAVLink vehicle backend (mavlink_vehicle.hpp): telemetry in, the autopilot's procedure and the
// flight node's set-points out.
#include "kestrel/kernel/mavlink/mavlink_vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "kestrel/kernel/home_frame.hpp"
#include "mavlink/channel.hpp"

namespace kestrel::kernel {

namespace mp = mavlink_proto;
namespace msg = mavlink::msg;
using mp::Intent;

namespace {
constexpr double kRetry_s = 1.0;
constexpr double kClimbWanted_mps = -0.3;  // NED: a set-point climbing faster than this asks for flight

}  // namespace

struct MavlinkVehicle::Impl {
  // Bound to loopback for an autopilot on loopback; otherwise on every interface (answering only it).
  explicit Impl(MavlinkVehicleOptions o)
      : opt(std::move(o)),
        ch(opt.host.rfind("127.", 0) == 0 ? "127.0.0.1" : "0.0.0.0", 0, opt.sysid, opt.compid, mavlink_io::signed_link(opt.key), mavlink_io::Endpoint{opt.host, opt.port}) {
    if (opt.key) ch.encoder().enable_signing({*opt.key, 1});
  }

  MavlinkVehicleOptions opt;
  mavlink_io::Channel ch;
  double t_s = 0;  // control-period time
  std::optional<gis::LatLonAlt> home;
  VehicleState state;
  VehicleStatus status;
  bool have_heartbeat = false, have_position = false, have_local = false, armed = false, guided_requested = false, link_lost = false;
  std::uint8_t autopilot = mp::kAutopilotGeneric;
  std::uint32_t custom_mode = 0;
  std::uint8_t landed_state = mp::kLandedOnGround;
  double last_beat_s = 0, last_position_s = 0, next_beat_s = 0, next_setpoint_s = 0, next_request_s = 0;
  double on_ground_since_s = 0;
  Setpoint sp;
  MavlinkPhase phase = MavlinkPhase::kIdle;
  std::vector<std::string> events, texts;
  std::map<std::uint16_t, std::uint8_t> acks;

  std::optional<Intent> mode() const { return mp::intent_of(custom_mode, autopilot); }

  void command(std::uint16_t cmd, std::array<float, 7> p) {
    msg::CommandLong c;
    c.target_system = opt.target_sysid, c.target_component = opt.target_compid, c.command = cmd;
    c.param1 = p[0], c.param2 = p[1], c.param3 = p[2], c.param4 = p[3], c.param5 = p[4], c.param6 = p[5], c.param7 = p[6];
    ch.send(c);
  }
  void send_mode(Intent i) {
    msg::SetMode m;
    m.target_system = opt.target_sysid;
    m.base_mode = mp::kFlagCustomMode | (armed ? mp::kFlagArmed : 0);
    m.custom_mode = mp::custom_mode(i, autopilot);
    ch.send(m);
  }
  void send_setpoint() {
    msg::SetPositionTargetLocalNed s;
    s.time_boot_ms = static_cast<std::uint32_t>(t_s * 1000);
    s.target_system = opt.target_sysid, s.target_component = opt.target_compid;
    s.coordinate_frame = mp::kFrameLocalNed;
    s.type_mask = mp::kIgnorePosition | mp::kIgnoreYawRate;
    s.vx = float(sp.vel_ned_mps.x()), s.vy = float(sp.vel_ned_mps.y()), s.vz = float(sp.vel_ned_mps.z());
    s.afx = float(sp.accel_ned_mps2.x()), s.afy = float(sp.accel_ned_mps2.y()), s.afz = float(sp.accel_ned_mps2.z());
    s.yaw = float(sp.yaw_rad);
    ch.send(s);
  }
  void heartbeat() {
    msg::Heartbeat hb;
    hb.type = mp::kTypeOnboardController, hb.autopilot = mp::kAutopilotInvalid, hb.mavlink_version = 3;
    ch.send(hb);
  }

  void handle(const mavlink::Frame& f) {
    if (f.sysid != opt.target_sysid) return;
    switch (f.msgid) {
      case msg::Heartbeat::kId: {
        if (f.compid != opt.target_compid) return;
        const auto hb = f.as<msg::Heartbeat>();
        have_heartbeat = true, last_beat_s = t_s, autopilot = hb.autopilot, custom_mode = hb.custom_mode;
        armed = hb.base_mode & mp::kFlagArmed;
        if (link_lost) link_lost = false;
        return;
      }
      case msg::LocalPositionNed::kId: {
        const auto lp = f.as<msg::LocalPositionNed>();
        state.pos_ned_m = Eigen::Vector3d(lp.x, lp.y, lp.z);
        state.vel_ned_mps = Eigen::Vector3d(lp.vx, lp.vy, lp.vz);
        have_local = true;
        last_position_s = t_s;
        return;
      }
      case msg::GlobalPositionInt::kId: {
        const auto gp = f.as<msg::GlobalPositionInt>();
        if (!home && have_local) {  // home: the origin of the autopilot's local frame, where this fix is at pos_ned_m
          const double amsl_m = gp.alt * 1e-3;
          const HomeFrame here(gis::LatLonAlt{gp.lat * 1e-7, gp.lon * 1e-7, amsl_m});
          const auto h = here.to_geodetic(-state.pos_ned_m);
          home = gis::LatLonAlt{h.lat_deg, h.lon_deg, amsl_m + state.pos_ned_m.z()};
        }
        have_position = true;
        last_position_s = t_s;
        return;
      }
      case msg::Attitude::kId: {
        const auto at = f.as<msg::Attitude>();
        state.roll_rad = at.roll, state.pitch_rad = at.pitch, state.yaw_rad = at.yaw;
        return;
      }
      case msg::ExtendedSysState::kId:
        landed_state = f.as<msg::ExtendedSysState>().landed_state;
        state.on_ground = landed_state == mp::kLandedOnGround;
        return;
      case msg::BatteryStatus::kId: {
        const auto b = f.as<msg::BatteryStatus>();
        if (b.battery_remaining >= 0) status.battery_pct = b.battery_remaining;
        return;
      }
      case msg::SysStatus::kId: {
        const auto s = f.as<msg::SysStatus>();
        if (s.battery_remaining >= 0 && !status.battery_pct) status.battery_pct = s.battery_remaining;
        return;
      }
      case msg::GpsRawInt::kId:
        if (f.as<msg::GpsRawInt>().fix_type >= 3) status.gps_age_s = 0, gps_fix_s = t_s;
        return;
      case msg::CommandAck::kId: {
        const auto a = f.as<msg::CommandAck>();
        acks[a.command] = a.result;
        return;
      }
      case msg::StatusText::kId: {
        const auto s = f.as<msg::StatusText>();
        std::string text(s.text.begin(), s.text.end());
        text = text.substr(0, text.find('\0'));
        if (texts.size() >= 100) texts.erase(texts.begin());
        texts.push_back(text);
        return;
      }
      default:
        return;
    }
  }
  double gps_fix_s = -1e300;

  void poll() {
    ch.poll([this](const mavlink::Frame& f) { handle(f); });
    if (have_position) status.gps_age_s = std::max(0.0, t_s - std::max(gps_fix_s, -1e9));
  }

  bool due_request() {
    if (t_s + 1e-9 < next_request_s) return false;
    next_request_s = t_s + kRetry_s;
    return true;
  }
  bool accepted(std::uint16_t cmd) const {
    const auto it = acks.find(cmd);
    return it != acks.end() && it->second == mp::kResultAccepted;
  }
  void to(MavlinkPhase p) {
    if (p == MavlinkPhase::kTakingOff) acks.erase(mp::kCmdNavTakeoff);  // this take-off's answer, not an old one
    phase = p;
    next_request_s = t_s;  // the next phase's request goes out at once
  }

  /// The autopilot's procedure (see the header's table).
  void step() {
    const bool climb = sp.vel_ned_mps.z() < kClimbWanted_mps;
    const bool in_guided = mode() == Intent::kGuided;
    switch (phase) {
      case MavlinkPhase::kIdle:
        if (state.on_ground && climb) to(armed ? MavlinkPhase::kTakingOff : MavlinkPhase::kArming);
        else if (!state.on_ground && armed) to(MavlinkPhase::kEnteringGuided);  // flying already: take over
        break;
      case MavlinkPhase::kArming:
        if (armed) to(MavlinkPhase::kTakingOff);
        else if (due_request()) command(mp::kCmdArmDisarm, {1, 0, 0, 0, 0, 0, 0});
        break;
      case MavlinkPhase::kTakingOff:
        if (!state.on_ground && state.alt_m() >= opt.takeoff_alt_m - 0.3) to(MavlinkPhase::kEnteringGuided);
        else if (!armed) to(MavlinkPhase::kArming);
        else if (due_request() && !accepted(mp::kCmdNavTakeoff))
          command(mp::kCmdNavTakeoff, {0, 0, 0, NAN, NAN, NAN, float(home->alt_m + opt.takeoff_alt_m)});
        break;
      case MavlinkPhase::kEnteringGuided:
        if (in_guided) {
          guided_requested = true;
          to(MavlinkPhase::kGuided);
        } else if (due_request()) {
          send_mode(Intent::kGuided);
        }
        break;
      case MavlinkPhase::kGuided:
        if (!in_guided) {
          events.push_back("autopilot.failsafe");
          texts.push_back("kestrel: the autopilot left guided mode (" +
                          std::string(mode() ? mp::intent_name(*mode()) : "unknown mode") + ")");
          guided_requested = false;
          to(MavlinkPhase::kAutopilot);
        } else if (state.on_ground && !climb && t_s - on_ground_since_s > 1.0) {
          to(MavlinkPhase::kDisarming);
        }
        break;
      case MavlinkPhase::kDisarming:
        if (!armed) to(MavlinkPhase::kIdle);
        else if (due_request()) command(mp::kCmdArmDisarm, {0, 0, 0, 0, 0, 0, 0});
        break;
      case MavlinkPhase::kAutopilot:
        if (state.on_ground && !armed) to(MavlinkPhase::kIdle);
        break;
    }
  }
};

MavlinkVehicle::MavlinkVehicle(MavlinkVehicleOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
MavlinkVehicle::~MavlinkVehicle() = default;

bool MavlinkVehicle::connect(Clock& clock, double timeout_s) {
  auto& m = *impl_;
  const Time until = clock.now() + from_seconds(timeout_s);
  Time next_beat = clock.now();
  while (!(m.have_heartbeat && m.home)) {
    if (clock.now() >= until) return false;
    if (clock.now() >= next_beat) m.heartbeat(), next_beat = clock.now() + from_seconds(0.5);
    m.poll();
    clock.sleep_until(clock.now() + from_seconds(0.005));
  }
  return true;
}

const std::string& MavlinkVehicle::name() const { return impl_->opt.name; }
gis::LatLonAlt MavlinkVehicle::home() const { return impl_->home.value_or(gis::LatLonAlt{}); }
double MavlinkVehicle::max_speed_mps() const { return impl_->opt.max_speed_mps; }
const VehicleState& MavlinkVehicle::state() const { return impl_->state; }
VehicleStatus MavlinkVehicle::status() const { return impl_->status; }
void MavlinkVehicle::send(const Setpoint& sp) { impl_->sp = sp; }
std::vector<std::string> MavlinkVehicle::take_events() {
  std::vector<std::string> e;
  e.swap(impl_->events);
  return e;
}

void MavlinkVehicle::advance(double dt_s) {
  auto& m = *impl_;
  m.t_s += dt_s;
  m.poll();
  if (!m.state.on_ground) m.on_ground_since_s = m.t_s;
  if (m.t_s >= m.next_beat_s) m.heartbeat(), m.next_beat_s = m.t_s + 1.0;
  if (m.have_heartbeat && !m.link_lost && m.t_s - m.last_beat_s > m.opt.link_timeout_s) {
    m.link_lost = true;
    m.events.push_back("autopilot.link_lost");
  }
  if (!m.home) return;
  m.step();
  // Set-points stream before and during guided control (PX4 enters OFFBOARD only on a live stream).
  const bool streaming = m.phase == MavlinkPhase::kEnteringGuided || m.phase == MavlinkPhase::kGuided;
  if (streaming && m.t_s + 1e-9 >= m.next_setpoint_s) {
    m.send_setpoint();
    m.next_setpoint_s = m.t_s + 1.0 / m.opt.setpoint_rate_hz;
  }
}

void MavlinkVehicle::arm(bool on) { impl_->command(mp::kCmdArmDisarm, {on ? 1.f : 0.f, 0, 0, 0, 0, 0, 0}); }
void MavlinkVehicle::takeoff(double height_m) {
  impl_->command(mp::kCmdNavTakeoff, {0, 0, 0, NAN, NAN, NAN, float(home().alt_m + height_m)});
}
void MavlinkVehicle::land() { impl_->command(mp::kCmdNavLand, {0, 0, 0, NAN, 0, 0, 0}); }
void MavlinkVehicle::return_to_launch() { impl_->command(mp::kCmdNavRtl, {0, 0, 0, 0, 0, 0, 0}); }
void MavlinkVehicle::set_mode(Intent intent) { impl_->send_mode(intent); }
void MavlinkVehicle::position_target(const Eigen::Vector3d& pos_ned_m, std::optional<double> yaw_rad) {
  msg::SetPositionTargetLocalNed s;
  s.target_system = impl_->opt.target_sysid, s.target_component = impl_->opt.target_compid;
  s.coordinate_frame = mp::kFrameLocalNed;
  s.type_mask = mp::kIgnoreVelocity | mp::kIgnoreAccel | mp::kIgnoreYawRate | (yaw_rad ? 0 : mp::kIgnoreYaw);
  s.x = float(pos_ned_m.x()), s.y = float(pos_ned_m.y()), s.z = float(pos_ned_m.z());
  s.yaw = float(yaw_rad.value_or(0));
  impl_->ch.send(s);
}

MavlinkPhase MavlinkVehicle::phase() const { return impl_->phase; }
bool MavlinkVehicle::armed() const { return impl_->armed; }
std::optional<Intent> MavlinkVehicle::mode() const { return impl_->mode(); }
const std::vector<std::string>& MavlinkVehicle::status_texts() const { return impl_->texts; }
std::optional<std::uint8_t> MavlinkVehicle::last_ack(std::uint16_t command) const {
  auto it = impl_->acks.find(command);
  return it == impl_->acks.end() ? std::nullopt : std::optional<std::uint8_t>(it->second);
}

}  // namespace kestrel::kernel
