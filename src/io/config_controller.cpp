// Section `controller` of a configuration: kang (SPEC §3–§5, the gain checks of Theorem 2), lee
// (Lee, Leok & McClamroch 2010) and px4 (the PX4-style cascade) parameters, and the actuator model.
#include "config_sections.hpp"

#include <cmath>
#include <string>

namespace quadsim::io::detail {

using nlohmann::json;

namespace {

control::KangParams parse_kang(const JsonObject& o) {
  control::KangParams k;
  const std::string mode = o.choice("attitude_mode", {"transport", "explicit", "paper"}, std::string("transport"));
  k.attitude_mode = mode == "transport" ? control::AttitudeMode::Transport
                    : mode == "explicit" ? control::AttitudeMode::Explicit
                                         : control::AttitudeMode::Paper;
  k.K_v = o.vec3("K_v", k.K_v);
  k.K_x = o.vec3("K_x", k.K_x);
  k.K_i = o.vec3("K_i", k.K_i);
  k.k_q = o.number("k_q", k.k_q);
  k.K_omega = o.vec3("K_omega", k.K_omega);
  k.lambda_q = o.number("lambda_q", k.lambda_q);
  k.lambda_u = o.number("lambda_u", k.lambda_u);
  k.k_psi = o.nonnegative("k_psi", k.k_psi);
  const std::string act = o.choice("actuator", {"ideal", "saturated"}, std::string("ideal"));
  k.actuator = act == "ideal" ? control::Actuator::Ideal : control::Actuator::Saturated;
  return k;
}

void check_kang_gains(const JsonObject& o, const control::KangParams& k) {
  auto positive3 = [&](const char* key, const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i)
      if (!(v[i] > 0))
        throw ConfigError(o.child_path(key) + "[" + std::to_string(i) + "]", "must be > 0 (got " + fmt(v[i]) + ")");
  };
  positive3("K_v", k.K_v);
  positive3("K_x", k.K_x);
  positive3("K_omega", k.K_omega);
  if (!(k.k_q > 0)) o.fail("k_q", "must be > 0 (got " + fmt(k.k_q) + ")");
  if (!(k.lambda_q > 0)) o.fail("lambda_q", "must be > 0 (got " + fmt(k.lambda_q) + ")");
  if (!(k.lambda_u >= 0)) o.fail("lambda_u", "must be >= 0 (got " + fmt(k.lambda_u) + ")");
  if (k.position_mode()) {
    // Hurwitz per axis of s³ + k_v s² + k_x s + k_i: 0 < k_i < k_v k_x; a partly zero K_i is no mode.
    for (int i = 0; i < 3; ++i) {
      const double lim = k.K_v[i] * k.K_x[i];
      if (!(k.K_i[i] > 0 && k.K_i[i] < lim))
        throw ConfigError(o.child_path("K_i") + "[" + std::to_string(i) + "]",
                          "must satisfy 0 < k_i < k_v*k_x = " + fmt(lim) + " for a Hurwitz position loop (got " +
                              fmt(k.K_i[i]) + "; all zero selects velocity mode)");
    }
  }
}


control::Actuator parse_actuator(const JsonObject& o, const model::VehicleParams& vehicle) {
  const std::string act = o.choice("actuator", {"ideal", "saturated"}, std::string("ideal"));
  if (act == "saturated" && !(vehicle.max_rotor_speed > 0))
    o.fail("actuator", "\"saturated\" needs vehicle.max_rotor_speed > 0");
  return act == "ideal" ? control::Actuator::Ideal : control::Actuator::Saturated;
}

}  // namespace

ControllerConfig parse_controller(const JsonObject& o, const model::VehicleParams& vehicle) {
  ControllerConfig c;
  const std::string type = o.choice("type", {"open_loop", "kang", "lee", "px4"});
  c.rate_hz = o.positive("rate_hz", c.rate_hz);
  if (c.rate_hz > 1e5) o.fail("rate_hz", "must be <= 1e5 Hz (got " + fmt(c.rate_hz) + ")");
  if (type == "open_loop") {
    c.type = ControllerConfig::Type::OpenLoop;
    c.rotor_speeds = o.vector("rotor_speeds", 4);
    for (int i = 0; i < 4; ++i)
      if (c.rotor_speeds[i] < 0)
        throw ConfigError(o.child_path("rotor_speeds") + "[" + std::to_string(i) + "]",
                          "must be >= 0 rad/s (got " + fmt(c.rotor_speeds[i]) + ")");
  } else if (type == "lee") {
    c.type = ControllerConfig::Type::Lee;
    c.lee = control::LeeParams::scaled_from_paper(vehicle);
    c.lee.k_x = o.positive("k_x", c.lee.k_x);
    c.lee.k_v = o.positive("k_v", c.lee.k_v);
    c.lee.k_R = o.positive("k_R", c.lee.k_R);
    c.lee.k_Omega = o.positive("k_Omega", c.lee.k_Omega);
    c.lee.actuator = parse_actuator(o, vehicle);
  } else if (type == "px4") {
    c.type = ControllerConfig::Type::Px4;
    c.px4 = control::Px4Params::defaults_for(vehicle);
    for (const Px4Key& k : kPx4Keys) {
      double* f = k.field(c.px4);
      *f = o.nonnegative(k.name, *f);
    }
    // PX4 sets x and y together (MPC_XY_*): mirror them.
    c.px4.position.pos_p.y() = c.px4.position.pos_p.x();
    c.px4.position.vel_p.y() = c.px4.position.vel_p.x();
    c.px4.position.vel_i.y() = c.px4.position.vel_i.x();
    c.px4.position.vel_d.y() = c.px4.position.vel_d.x();
    const double tilt_deg = o.positive("MPC_TILTMAX_AIR", c.px4.position.tilt_max / kRadPerDeg);
    if (tilt_deg > 180.0) o.fail("MPC_TILTMAX_AIR", "must be in (0, 180] degrees (got " + fmt(tilt_deg) + ")");
    c.px4.position.tilt_max = tilt_deg * kRadPerDeg;
    if (c.px4.attitude.yaw_weight > 1.0)
      o.fail("MC_YAW_WEIGHT", "must be in [0, 1] (got " + fmt(c.px4.attitude.yaw_weight) + ")");
    c.px4.actuator = parse_actuator(o, vehicle);
    try {
      c.px4.validate();
    } catch (const std::invalid_argument& e) {
      o.fail("", e.what());
    }
  } else {
    c.type = ControllerConfig::Type::Kang;
    c.kang = parse_kang(o);
    check_kang_gains(o, c.kang);
    if (c.kang.actuator == control::Actuator::Saturated && !(vehicle.max_rotor_speed > 0))
      o.fail("actuator", "\"saturated\" needs vehicle.max_rotor_speed > 0");
  }
  o.finish();
  return c;
}

}  // namespace quadsim::io::detail
