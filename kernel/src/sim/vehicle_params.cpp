// Vehicle parameter files: presets and the strict JSON reader (see vehicle_params.hpp).
#include "kestrel/kernel/sim/vehicle_params.hpp"

#include "kestrel/kernel/sim/sensors.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

namespace kestrel::kernel::sim {

VehicleParams rmax_params() { return VehicleParams{}; }

VehicleParams quadrotor_params() {
  VehicleParams p;
  p.name = "quadrotor";
  auto& a = p.airframe;
  a.mass_kg = 1.5;
  a.inertia_kgm2 = {0.02, 0.02, 0.035};
  a.max_thrust_N = 32.0;
  a.thrust_time_constant_s = 0.04;
  a.max_torque_Nm = {0.8, 0.8, 0.25};
  a.torque_time_constant_s = 0.03;
  a.drag_h_Ns_per_m = 0.12;
  a.drag_v_Ns_per_m = 0.2;
  a.drag_quad_h_Ns2_per_m2 = 0.02;
  a.rot_damping_Nms = {0.01, 0.01, 0.01};
  a.max_tilt_deg = 35;
  a.max_horiz_speed_mps = 15;
  a.max_climb_mps = 3;
  a.max_descent_mps = 2;
  a.max_yaw_rate_dps = 90;
  auto& c = p.controller;
  c.vel_gain_per_s = 3.0;
  c.vel_int_gain_per_s2 = 1.2;
  c.att_gain_per_s = 10.0;
  c.rate_gain_per_s = 30.0;
  auto& b = p.battery;
  b.capacity_Wh = 80;
  b.hover_power_W = 220;
  b.avionics_W = 5;
  auto& s = p.sensors;
  s.gps_noise_h_m = 0.10;
  s.gps_noise_v_m = 0.2;
  s.gps_bias_m = 0.08;
  s.accel_noise_mps2 = 0.1;
  s.gyro_noise_radps = 0.004;
  return p;
}

namespace {

using nlohmann::json;

/// Walks a parsed object with a whitelist of keys; errors name the file and the key's line.
class Reader {
 public:
  Reader(std::string_view text, std::string source) : text_(text), source_(std::move(source)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw ConfigError(source_ + ":" + std::to_string(line_of(key)) + ": " + what);
  }

  int line_of(const std::string& key) const {
    size_t pos = text_.find("\"" + key + "\"");
    if (pos == std::string_view::npos) return 1;
    int line = 1;
    for (size_t i = 0; i < pos; ++i) line += text_[i] == '\n';
    return line;
  }

  using Handlers = std::map<std::string, std::function<void(const json&, const std::string&)>>;

  void object(const json& j, const std::string& path, const Handlers& h) const {
    if (!j.is_object()) fail(path, "'" + path + "' must be an object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      auto f = h.find(it.key());
      if (f == h.end()) {
        std::string known;
        for (auto& [k, _] : h) known += (known.empty() ? "" : ", ") + k;
        fail(it.key(), "unknown key '" + it.key() + "'" + (path.empty() ? "" : " in '" + path + "'") +
                           " (expected one of: " + known + ")");
      }
      f->second(it.value(), it.key());
    }
  }

  double number(const json& j, const std::string& key, double lo, double hi) const {
    if (!j.is_number()) fail(key, "'" + key + "' must be a number");
    double v = j.get<double>();
    if (!std::isfinite(v) || v < lo || v > hi) {
      std::ostringstream os;
      os << "'" << key << "' = " << v << " is out of range [" << lo << ", " << hi << "]";
      fail(key, os.str());
    }
    return v;
  }

  Eigen::Vector3d vec3(const json& j, const std::string& key, double lo, double hi) const {
    if (!j.is_array() || j.size() != 3) fail(key, "'" + key + "' must be an array of 3 numbers");
    return {number(j[0], key, lo, hi), number(j[1], key, lo, hi), number(j[2], key, lo, hi)};
  }

 private:
  std::string_view text_;
  std::string source_;
};

#define KESTREL_NUM(obj, field, lo, hi) \
  {#field, [&](const json& v, const std::string& k) { obj.field = r.number(v, k, lo, hi); }}
#define KESTREL_VEC(obj, field, lo, hi) \
  {#field, [&](const json& v, const std::string& k) { obj.field = r.vec3(v, k, lo, hi); }}

}  // namespace

VehicleParams parse_vehicle_params(std::string_view text, const std::string& source) {
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    int line = 1;
    for (size_t i = 0; i < e.byte && i < text.size(); ++i) line += text[i] == '\n';
    std::string msg = e.what();
    auto p = msg.find("parse error");
    throw ConfigError(source + ":" + std::to_string(line) + ": invalid JSON: " +
                      (p == std::string::npos ? msg : msg.substr(p)));
  } catch (const json::exception& e) {  // a number beyond double's range (406), say
    throw ConfigError(source + ": invalid JSON: " + e.what());
  }
  Reader r(text, source);
  if (!j.is_object()) r.fail("", "a vehicle file is a JSON object");
  VehicleParams p;
  if (auto b = j.find("base"); b != j.end()) {
    if (*b == "rmax") p = rmax_params();
    else if (*b == "quadrotor") p = quadrotor_params();
    else r.fail("base", "'base' must be \"rmax\" or \"quadrotor\"");
  }
  auto& a = p.airframe;
  auto& c = p.controller;
  auto& bt = p.battery;
  auto& s = p.sensors;
  auto& pt = p.ptu;
  auto& w = p.wind;
  Reader::Handlers airframe{
      KESTREL_NUM(a, mass_kg, 0.05, 5000), KESTREL_VEC(a, inertia_kgm2, 1e-5, 1e5),
      KESTREL_NUM(a, max_thrust_N, 0.1, 1e6), KESTREL_NUM(a, thrust_time_constant_s, 0.001, 5),
      KESTREL_VEC(a, max_torque_Nm, 1e-4, 1e6), KESTREL_NUM(a, torque_time_constant_s, 0.001, 5),
      KESTREL_NUM(a, drag_h_Ns_per_m, 0, 1e4), KESTREL_NUM(a, drag_v_Ns_per_m, 0, 1e4),
      KESTREL_NUM(a, drag_quad_h_Ns2_per_m2, 0, 1e4), KESTREL_VEC(a, rot_damping_Nms, 0, 1e5),
      KESTREL_NUM(a, max_tilt_deg, 5, 60), KESTREL_NUM(a, max_horiz_speed_mps, 0.5, 60),
      KESTREL_NUM(a, max_climb_mps, 0.2, 20), KESTREL_NUM(a, max_descent_mps, 0.2, 20),
      KESTREL_NUM(a, max_yaw_rate_dps, 1, 720)};
  Reader::Handlers controller{
      KESTREL_NUM(c, vel_gain_per_s, 0.1, 50), KESTREL_NUM(c, vel_int_gain_per_s2, 0, 50),
      KESTREL_NUM(c, vel_int_limit_mps2, 0, 20), KESTREL_NUM(c, att_gain_per_s, 0.1, 100),
      KESTREL_NUM(c, rate_gain_per_s, 0.1, 500), KESTREL_NUM(c, yaw_gain_per_s, 0.1, 50)};
  Reader::Handlers battery{
      KESTREL_NUM(bt, capacity_Wh, 0.1, 1e6), KESTREL_NUM(bt, hover_power_W, 0.1, 1e6),
      KESTREL_NUM(bt, avionics_W, 0, 1e5),  KESTREL_NUM(bt, low_pct, 0, 100),
      KESTREL_NUM(bt, critical_pct, 0, 100), KESTREL_NUM(bt, initial_pct, 0, 100)};
  Reader::Handlers sensors{
      KESTREL_NUM(s, imu_rate_hz, 100, 2000), KESTREL_NUM(s, accel_noise_mps2, 0, 10),
      KESTREL_NUM(s, gyro_noise_radps, 0, 1), KESTREL_NUM(s, accel_bias_mps2, 0, 2),
      KESTREL_NUM(s, gyro_bias_radps, 0, 0.2), KESTREL_NUM(s, accel_bias_walk, 0, 1),
      KESTREL_NUM(s, gyro_bias_walk, 0, 0.1), KESTREL_NUM(s, gps_rate_hz, 0.5, 50),
      KESTREL_NUM(s, gps_noise_h_m, 0, 50), KESTREL_NUM(s, gps_noise_v_m, 0, 50),
      KESTREL_NUM(s, gps_bias_m, 0, 50), KESTREL_NUM(s, gps_bias_tau_s, 1, 1e5),
      KESTREL_NUM(s, gps_vel_noise_mps, 0, 10), KESTREL_NUM(s, baro_rate_hz, 1, 500),
      KESTREL_NUM(s, baro_noise_m, 0, 20), KESTREL_NUM(s, baro_bias_m, 0, 50),
      KESTREL_NUM(s, mag_rate_hz, 1, 500), KESTREL_NUM(s, mag_noise, 0, 1),
      KESTREL_NUM(s, mag_declination_deg, -180, 180), KESTREL_NUM(s, mag_inclination_deg, -90, 90)};
  Reader::Handlers ptu{
      KESTREL_NUM(pt, pan_rate_dps, 1, 1000), KESTREL_NUM(pt, tilt_rate_dps, 1, 1000),
      KESTREL_NUM(pt, pan_min_deg, -360, 360), KESTREL_NUM(pt, pan_max_deg, -360, 360),
      KESTREL_NUM(pt, tilt_min_deg, -180, 180), KESTREL_NUM(pt, tilt_max_deg, -180, 180)};
  Reader::Handlers wind{
      KESTREL_VEC(w, mean_ned_mps, -60, 60), KESTREL_NUM(w, gust_sigma_mps, 0, 30),
      KESTREL_NUM(w, gust_tau_s, 0.05, 600)};
  Reader::Handlers top{
      {"base", [](const json&, const std::string&) {}},
      {"name", [&](const json& v, const std::string& k) {
         if (!v.is_string()) r.fail(k, "'name' must be a string");
         p.name = v.get<std::string>();
       }},
      {"airframe", [&](const json& v, const std::string& k) { r.object(v, k, airframe); }},
      {"controller", [&](const json& v, const std::string& k) { r.object(v, k, controller); }},
      {"battery", [&](const json& v, const std::string& k) { r.object(v, k, battery); }},
      {"sensors", [&](const json& v, const std::string& k) { r.object(v, k, sensors); }},
      {"ptu", [&](const json& v, const std::string& k) { r.object(v, k, ptu); }},
      {"wind", [&](const json& v, const std::string& k) { r.object(v, k, wind); }},
      KESTREL_NUM(p, sim_rate_hz, 100, 5000),
      {"seed", [&](const json& v, const std::string& k) {
         if (!v.is_number_unsigned()) r.fail(k, "'seed' must be a non-negative integer");
         p.seed = v.get<uint64_t>();
       }}};
  r.object(j, "", top);
  if (bt.critical_pct > bt.low_pct) r.fail("critical_pct", "'critical_pct' must not exceed 'low_pct'");
  if (pt.pan_min_deg > pt.pan_max_deg) r.fail("pan_min_deg", "'pan_min_deg' must not exceed 'pan_max_deg'");
  if (pt.tilt_min_deg > pt.tilt_max_deg) r.fail("tilt_min_deg", "'tilt_min_deg' must not exceed 'tilt_max_deg'");
  if (a.max_thrust_N < 1.2 * a.mass_kg * 9.81)
    r.fail("max_thrust_N", "'max_thrust_N' must be at least 1.2 times the weight to fly");
  return p;
}

#undef KESTREL_NUM
#undef KESTREL_VEC

VehicleParams load_vehicle_params(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file.string() + ":1: cannot open the vehicle file");
  std::string text((std::istreambuf_iterator<char>(in)), {});
  return parse_vehicle_params(text, file.string());
}

kernel::FlightStackParams flight_stack_params(const VehicleParams& p, const kernel::EkfParams& ekf) {
  kernel::FlightStackParams f;
  f.ekf = ekf;
  const auto& a = p.airframe;
  auto& c = f.controller;
  c.mass_kg = a.mass_kg;
  c.inertia_kgm2 = a.inertia_kgm2;
  c.max_thrust_N = a.max_thrust_N;
  c.rot_damping_Nms = a.rot_damping_Nms;
  c.max_tilt_deg = a.max_tilt_deg;
  c.max_horiz_speed_mps = a.max_horiz_speed_mps;
  c.max_climb_mps = a.max_climb_mps;
  c.max_descent_mps = a.max_descent_mps;
  c.max_yaw_rate_dps = a.max_yaw_rate_dps;
  c.gains = p.controller;
  f.field_ned = earth_field_ned(p.sensors.mag_declination_deg, p.sensors.mag_inclination_deg);
  return f;
}

}  // namespace kestrel::kernel::sim
