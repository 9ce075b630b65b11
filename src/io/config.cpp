// Configuration parsing and validation (the key names are the contract of issues 2–5).
#include "quadsim/io/json_util.hpp"
#include "quadsim/io/config.hpp"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>
#include <type_traits>
#include <variant>

namespace quadsim::io {

using nlohmann::json;

namespace {

std::string fmt(double x) { return format_number(x); }

// vehicle.rotor_dynamics (SPEC §2 "Rotor dynamics"): {"enabled": true (default when the section is
// given), "time_constant_up": τ_up [s], "time_constant_down": τ_dn [s] (default τ_up)}. Disabled, the
// time constants are still validated but dropped, so the resolved config equals one without the section.
model::RotorDynamicsParams parse_rotor_dynamics(const JsonObject& o, const model::VehicleParams& v) {
  model::RotorDynamicsParams r;
  // Unknown keys first: a misspelt time constant gets its did-you-mean, not "time_constant_up: missing".
  for (const char* key : {"enabled", "time_constant_up", "time_constant_down"}) o.accept(key);
  o.finish();
  const bool enabled = o.boolean("enabled", true);
  if (!enabled) {
    if (o.has("time_constant_up")) o.positive("time_constant_up");
    if (o.has("time_constant_down")) o.positive("time_constant_down");
    return r;
  }
  r.enabled = true;
  r.time_constant_up = o.positive("time_constant_up");
  r.time_constant_down = o.positive("time_constant_down", r.time_constant_up);
  // The plant clamps the command to [0, Ω_max]: a lag without a top speed is not a rotor.
  if (!(v.max_rotor_speed > 0)) o.fail("", "rotor dynamics need vehicle.max_rotor_speed > 0 (the clamp of the command)");
  return r;
}

model::VehicleParams parse_vehicle(const JsonObject& o) {
  model::VehicleParams v;
  o.accept("description");
  v.mass = o.positive("mass");
  v.inertia = o.positive_vec3("inertia");
  v.gravity = o.positive("gravity", model::kStandardGravity);
  v.arm_length = o.positive("arm_length");
  v.thrust_coefficient = o.positive("thrust_coefficient");
  v.torque_coefficient = o.positive("torque_coefficient");
  v.rotor_inertia = o.nonnegative("rotor_inertia", 0.0);
  // Optional: only the saturated actuator and the rotor lag need it (0 = not given).
  if (o.has("max_rotor_speed")) v.max_rotor_speed = o.positive("max_rotor_speed");
  if (auto r = o.optional_object("rotor_dynamics")) v.rotor_dynamics = parse_rotor_dynamics(*r, v);
  o.finish();
  return v;
}

math::Quat parse_attitude(const JsonObject& o, std::vector<std::string>& notes) {
  const bool has_q = o.has("quaternion"), has_aa = o.has("axis_angle");
  if (has_q == has_aa) o.fail("", "give exactly one of \"quaternion\" [w,x,y,z] or \"axis_angle\" {axis, angle_deg}");
  if (has_q) {
    const Eigen::VectorXd q = o.vector("quaternion", 4);
    const double norm = q.norm();
    if (!(norm > 1e-9)) o.fail("quaternion", "must be a unit quaternion [w,x,y,z] (got a zero quaternion)");
    if (std::abs(norm - 1.0) > 1e-2)
      o.fail("quaternion", "must be a unit quaternion [w,x,y,z] (got norm " + fmt(norm) + ")");
    if (std::abs(norm - 1.0) > 1e-12)
      notes.push_back(o.child_path("quaternion") + ": norm " + fmt(norm) + " normalised to 1");
    o.finish();
    return math::quat(q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm);
  }
  const JsonObject aa = o.object("axis_angle");
  const Eigen::Vector3d axis = aa.vec3("axis");
  if (!(axis.norm() > 1e-9)) aa.fail("axis", "must be a non-zero vector (got [0,0,0])");
  const double angle = aa.number("angle_deg") * math::kPi / 180.0;
  aa.finish();
  o.finish();
  return math::q_axis(axis.normalized(), angle);
}

InitialStateConfig parse_initial_state(const JsonObject& o, std::vector<std::string>& notes) {
  InitialStateConfig s;
  s.position_W = o.vec3("position", Eigen::Vector3d::Zero());
  s.velocity_W = o.vec3("velocity", Eigen::Vector3d::Zero());
  s.body_rate_B = o.vec3("body_rate", Eigen::Vector3d::Zero());
  if (auto a = o.optional_object("attitude")) s.attitude_WB = parse_attitude(*a, notes);
  o.finish();
  return s;
}

IntegratorConfig parse_integrator(const JsonObject& o) {
  IntegratorConfig c;
  const std::string type = o.choice("type", {"cvode", "rk4"}, std::string("cvode"));
  if (type == "cvode") {
    c.type = IntegratorConfig::Type::Cvode;
    const std::string m = o.choice("method", {"adams", "bdf"}, std::string("adams"));
    c.cvode.method = m == "adams" ? sim::CvodeSettings::Method::Adams : sim::CvodeSettings::Method::Bdf;
    c.cvode.rtol = o.number("rtol", c.cvode.rtol);
    if (!(c.cvode.rtol >= 1e-14 && c.cvode.rtol <= 1e-2))
      o.fail("rtol", "must be in [1e-14, 1e-2] (got " + fmt(c.cvode.rtol) + ")");
    c.cvode.atol = o.number("atol", c.cvode.atol);
    if (!(c.cvode.atol >= 1e-16 && c.cvode.atol <= 1.0))
      o.fail("atol", "must be in [1e-16, 1] (got " + fmt(c.cvode.atol) + ")");
    c.cvode.max_steps_per_period = o.integer("max_steps_per_period", c.cvode.max_steps_per_period, 10, 10'000'000);
    c.cvode.initial_step = o.nonnegative("initial_step", 1e-5 * std::sqrt(c.cvode.rtol / 1e-8));
    c.cvode.max_order = static_cast<int>(o.integer("max_order", 0, 0, m == "adams" ? 12 : 5));
    c.cvode.fixed_length_vector = o.choice("vector", {"fixed", "serial"}, std::string("fixed")) == "fixed";
    // CVODE's own default. 0.5 saves 8 % of a default flight's instructions at unchanged accuracy at
    // rtol 1e-8, but makes the closed-form yaw spin-up at 1e-10 4.5x less accurate (docs/performance.md).
    c.cvode.nonlinear_conv_coef = o.positive("nonlinear_conv_coef", 0.1);
    // CVODE's default 10. The default Monte-Carlo study sets 4 (measured on its flights: 8 % fewer
    // instructions, same accuracy); not the general default because the closed-form yaw spin-up at
    // rtol 1e-10 is 1.6x less accurate with 4 (docs/performance.md).
    c.cvode.eta_max_early_step = o.number("eta_max_early_step", 10.0);
    if (m == "bdf")
      c.cvode.analytic_jacobian =
          o.choice("jacobian", {"analytic", "difference_quotient"}, std::string("analytic")) == "analytic";
    if (!(c.cvode.eta_max_early_step > 1.0 && c.cvode.eta_max_early_step <= 1e4))
      o.fail("eta_max_early_step", "must be in (1, 1e4] (got " + fmt(c.cvode.eta_max_early_step) + ")");
    if (c.cvode.nonlinear_conv_coef > 1.0)
      o.fail("nonlinear_conv_coef", "must be in (0, 1] (got " + fmt(c.cvode.nonlinear_conv_coef) + ")");
  } else {
    c.type = IntegratorConfig::Type::Rk4;
    c.rk4_substeps = static_cast<int>(o.integer("substeps", 1, 1, 100000));
  }
  o.finish();
  return c;
}

SimulationConfig parse_simulation(const JsonObject& o) {
  SimulationConfig s;
  s.duration = o.positive("duration", s.duration);
  if (s.duration > 1e5) o.fail("duration", "must be <= 1e5 s (got " + fmt(s.duration) + ")");
  s.output_rate_hz = o.positive("output_rate_hz", s.output_rate_hz);
  if (auto i = o.optional_object("integrator")) s.integrator = parse_integrator(*i);
  if (auto d = o.optional_object("divergence")) {
    s.divergence.max_position = d->positive("max_position", s.divergence.max_position);
    s.divergence.max_velocity = d->positive("max_velocity", s.divergence.max_velocity);
    s.divergence.max_body_rate = d->positive("max_body_rate", s.divergence.max_body_rate);
    d->finish();
  }
  s.max_total_steps = o.integer("max_total_steps", s.max_total_steps, 1, 1'000'000'000'000L);
  o.finish();
  return s;
}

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

/// The PX4 parameters a config may set (PX4's names and units; MPC_TILTMAX_AIR in degrees as in PX4),
/// each bound to its field of Px4Params. Absent ones keep PX4's defaults (Px4Params::defaults_for).
struct Px4Key {
  const char* name;
  double* (*field)(control::Px4Params&);
};
const Px4Key kPx4Keys[] = {
    {"MPC_XY_P", [](control::Px4Params& p) { return &p.position.pos_p.x(); }},
    {"MPC_Z_P", [](control::Px4Params& p) { return &p.position.pos_p.z(); }},
    {"MPC_XY_VEL_P_ACC", [](control::Px4Params& p) { return &p.position.vel_p.x(); }},
    {"MPC_XY_VEL_I_ACC", [](control::Px4Params& p) { return &p.position.vel_i.x(); }},
    {"MPC_XY_VEL_D_ACC", [](control::Px4Params& p) { return &p.position.vel_d.x(); }},
    {"MPC_Z_VEL_P_ACC", [](control::Px4Params& p) { return &p.position.vel_p.z(); }},
    {"MPC_Z_VEL_I_ACC", [](control::Px4Params& p) { return &p.position.vel_i.z(); }},
    {"MPC_Z_VEL_D_ACC", [](control::Px4Params& p) { return &p.position.vel_d.z(); }},
    {"MPC_XY_VEL_MAX", [](control::Px4Params& p) { return &p.position.vel_max_xy; }},
    {"MPC_Z_VEL_MAX_UP", [](control::Px4Params& p) { return &p.position.vel_max_up; }},
    {"MPC_Z_VEL_MAX_DN", [](control::Px4Params& p) { return &p.position.vel_max_down; }},
    {"MC_ROLL_P", [](control::Px4Params& p) { return &p.attitude.p.x(); }},
    {"MC_PITCH_P", [](control::Px4Params& p) { return &p.attitude.p.y(); }},
    {"MC_YAW_P", [](control::Px4Params& p) { return &p.attitude.p.z(); }},
    {"MC_YAW_WEIGHT", [](control::Px4Params& p) { return &p.attitude.yaw_weight; }},
    {"MC_ROLLRATE_P", [](control::Px4Params& p) { return &p.rate.p.x(); }},
    {"MC_ROLLRATE_I", [](control::Px4Params& p) { return &p.rate.i.x(); }},
    {"MC_ROLLRATE_D", [](control::Px4Params& p) { return &p.rate.d.x(); }},
    {"MC_PITCHRATE_P", [](control::Px4Params& p) { return &p.rate.p.y(); }},
    {"MC_PITCHRATE_I", [](control::Px4Params& p) { return &p.rate.i.y(); }},
    {"MC_PITCHRATE_D", [](control::Px4Params& p) { return &p.rate.d.y(); }},
    {"MC_YAWRATE_P", [](control::Px4Params& p) { return &p.rate.p.z(); }},
    {"MC_YAWRATE_I", [](control::Px4Params& p) { return &p.rate.i.z(); }},
    {"MC_YAWRATE_D", [](control::Px4Params& p) { return &p.rate.d.z(); }},
};
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

control::Actuator parse_actuator(const JsonObject& o, const model::VehicleParams& vehicle) {
  const std::string act = o.choice("actuator", {"ideal", "saturated"}, std::string("ideal"));
  if (act == "saturated" && !(vehicle.max_rotor_speed > 0))
    o.fail("actuator", "\"saturated\" needs vehicle.max_rotor_speed > 0");
  return act == "ideal" ? control::Actuator::Ideal : control::Actuator::Saturated;
}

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

/// reference: {type, ...generator keys..., heading: {psi0, rate}, dt_shaping: {...}}.
void parse_reference(const JsonObject& o, const Eigen::Vector3d& x0, control::Reference& ref,
                     control::DtShapingParams& dt, double gravity) {
  const std::string type = o.choice("type", {"hover", "velocity_steps", "sine_velocity", "circle"}, std::string("hover"));
  control::PositionReference pos;
  if (type == "hover") {
    pos = control::HoverReference{o.vec3("position", x0)};
  } else if (type == "velocity_steps") {
    control::VelocityStepsReference r;
    r.x0 = o.vec3("start_position", x0);
    r.levels = o.vec3_list("levels", 1);
    r.switch_times = o.has("switch_times") ? o.number_list("switch_times", 0) : std::vector<double>{};
    if (!o.has("switch_times")) o.accept("switch_times");
    if (r.switch_times.size() + 1 != r.levels.size())
      o.fail("switch_times", "must have one entry fewer than levels (" + std::to_string(r.levels.size() - 1) +
                                 "; got " + std::to_string(r.switch_times.size()) + ")");
    for (std::size_t i = 0; i < r.switch_times.size(); ++i) {
      const double lo = i == 0 ? 0.0 : r.switch_times[i - 1];
      if (!(r.switch_times[i] > lo) && !(i == 0 && r.switch_times[i] >= 0.0))
        throw ConfigError(o.child_path("switch_times") + "[" + std::to_string(i) + "]",
                          "must be increasing and >= 0 (got " + fmt(r.switch_times[i]) + ")");
    }
    r.rise_time = o.nonnegative("rise_time", 0.0);
    pos = r;
  } else if (type == "sine_velocity") {
    control::SineVelocityReference r;
    r.x0 = o.vec3("start_position", x0);
    r.amplitude = o.vec3("amplitude");
    r.frequency_hz = o.positive("frequency_hz");
    r.phase_rad = o.number("phase_rad", 0.0);
    pos = r;
  } else {
    control::CircleReference r;
    r.x0 = o.vec3("start_position", x0);
    r.radius = o.nonnegative("radius");
    r.angular_rate = o.number("angular_rate");
    pos = r;
  }
  control::HeadingReference heading;
  if (auto h = o.optional_object("heading")) {
    heading.psi0 = h->number("psi0", 0.0);
    heading.rate = h->number("rate", 0.0);
    h->finish();
  }
  if (auto d = o.optional_object("dt_shaping")) {
    dt.enabled = d->boolean("enabled", dt.enabled);
    dt.a = d->positive("a", dt.a);
    dt.s0 = d->positive("s0", gravity);
    dt.rate_matched = d->boolean("rate_matched", dt.rate_matched);
    d->finish();
  } else {
    dt.s0 = gravity;
  }
  o.finish();
  try {
    ref = control::Reference(pos, heading);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(o.path(), e.what());
  }
}

verify::ChecksConfig parse_checks(const JsonObject& o) {
  verify::ChecksConfig c;
  if (o.has("lyapunov_Q")) {
    const json& q = o.raw("lyapunov_Q");
    const std::string p = o.child_path("lyapunov_Q");
    // A number s (Q = s I), a diagonal [q1..qn], or a full matrix [[..],..]; the dimension is checked
    // against the mode (6 or 9) when the certificate is built.
    if (q.is_number()) {
      c.lyapunov_Q = Eigen::MatrixXd::Identity(1, 1) * o.positive("lyapunov_Q");
    } else if (q.is_array() && !q.empty() && q[0].is_number()) {
      const std::vector<double> d = o.number_list("lyapunov_Q", 1);
      c.lyapunov_Q = Eigen::VectorXd::Map(d.data(), d.size()).asDiagonal();
    } else if (q.is_array() && !q.empty() && q[0].is_array()) {
      const std::size_t n = q.size();
      c.lyapunov_Q.resize(n, n);
      for (std::size_t i = 0; i < n; ++i) {
        const std::string pi = p + "[" + std::to_string(i) + "]";
        if (!q[i].is_array() || q[i].size() != n) throw ConfigError(pi, "must be a row of " + std::to_string(n) + " numbers");
        for (std::size_t k = 0; k < n; ++k) {
          if (!q[i][k].is_number()) throw ConfigError(pi + "[" + std::to_string(k) + "]", "must be a number");
          c.lyapunov_Q(i, k) = q[i][k].get<double>();
        }
      }
    } else {
      throw ConfigError(p, "must be a number, a diagonal (array of numbers) or a matrix (array of rows)");
    }
  } else {
    o.accept("lyapunov_Q");
  }
  c.min_ud_norm = o.nonnegative("min_ud_norm", c.min_ud_norm);
  c.min_qtilde0 = o.number("min_qtilde0", c.min_qtilde0);
  if (!(c.min_qtilde0 >= 0 && c.min_qtilde0 <= 1)) o.fail("min_qtilde0", "must be in [0, 1] (got " + fmt(c.min_qtilde0) + ")");
  if (o.has("omega_bound_min_ud_norm")) c.omega_bound_min_ud_norm = o.nonnegative("omega_bound_min_ud_norm", 0.0);
  else o.accept("omega_bound_min_ud_norm");
  if (o.has("omega_bound_min_qtilde0")) {
    c.omega_bound_min_qtilde0 = o.number("omega_bound_min_qtilde0", 0.0);
    if (!(c.omega_bound_min_qtilde0 >= 0 && c.omega_bound_min_qtilde0 <= 1))
      o.fail("omega_bound_min_qtilde0", "must be in [0, 1] (got " + fmt(c.omega_bound_min_qtilde0) + ")");
  } else {
    o.accept("omega_bound_min_qtilde0");
  }
  c.min_decay_rate = o.number("min_decay_rate", c.min_decay_rate);
  c.min_fit_r_squared = o.number("min_fit_r_squared", c.min_fit_r_squared);
  if (!(c.min_fit_r_squared >= 0 && c.min_fit_r_squared <= 1))
    o.fail("min_fit_r_squared", "must be in [0, 1] (got " + fmt(c.min_fit_r_squared) + ")");
  c.decay_envelope_factor = o.number("decay_envelope_factor", c.decay_envelope_factor);
  if (!(c.decay_envelope_factor >= 1)) o.fail("decay_envelope_factor", "must be >= 1 (got " + fmt(c.decay_envelope_factor) + ")");
  c.lyapunov_floor = o.positive("lyapunov_floor", c.lyapunov_floor);
  c.lyapunov_rise_tolerance = o.nonnegative("lyapunov_rise_tolerance", c.lyapunov_rise_tolerance);
  c.envelope_tolerance = o.nonnegative("envelope_tolerance", c.envelope_tolerance);
  c.converged_position = o.positive("converged_position", c.converged_position);
  c.converged_velocity = o.positive("converged_velocity", c.converged_velocity);
  c.converged_attitude_deg = o.positive("converged_attitude_deg", c.converged_attitude_deg);
  c.converged_body_rate = o.positive("converged_body_rate", c.converged_body_rate);
  o.finish();
  return c;
}

bool near_integer(double x, double tol) { return std::abs(x - std::round(x)) <= tol * std::max(1.0, std::abs(x)); }

}  // namespace

Config parse_config(const json& document, const std::string& source) {
  Config c;
  c.source = source;
  const JsonObject root(document, "");
  root.accept("description");  // free text for humans
  root.accept("$schema");
  c.vehicle = parse_vehicle(root.object("vehicle"));
  if (auto s = root.optional_object("initial_state")) c.initial_state = parse_initial_state(*s, c.notes);
  if (auto s = root.optional_object("simulation")) c.simulation = parse_simulation(*s);
  c.controller = parse_controller(root.object("controller"), c.vehicle);
  const bool kang = c.controller.type == ControllerConfig::Type::Kang;
  if (auto r = root.optional_object("reference")) {
    if (c.controller.type == ControllerConfig::Type::OpenLoop)
      r->fail("", "a reference needs a closed-loop controller (controller.type \"kang\", \"lee\" or \"px4\")");
    // DT shaping (docs/spec.md §3) belongs to Kang's law; the other laws track the reference itself.
    if (!kang && document.at("reference").contains("dt_shaping") && document["reference"]["dt_shaping"].is_object() &&
        document["reference"]["dt_shaping"].value("enabled", true))
      throw ConfigError("reference.dt_shaping", std::string("applies to controller.type \"kang\" only (got \"") +
                                                    to_string(c.controller.type) + "\"); remove it or set \"enabled\": false");
    parse_reference(*r, c.initial_state.position_W, c.reference, c.dt_shaping, c.vehicle.gravity);
  } else {
    c.reference = control::Reference(control::HoverReference{c.initial_state.position_W});
    c.dt_shaping.s0 = c.vehicle.gravity;
  }
  if (!kang) c.dt_shaping.enabled = false;

  if (auto s = root.optional_object("checks")) c.checks = parse_checks(*s);
  root.accept("montecarlo");  // read by the Monte-Carlo layer (parse_montecarlo)

  // Cross-field rules.
  const double per_output = c.controller.rate_hz / c.simulation.output_rate_hz;
  if (!(per_output >= 1.0 - 1e-9) || !near_integer(per_output, 1e-9))
    throw ConfigError("simulation.output_rate_hz",
                      "must divide controller.rate_hz = " + fmt(c.controller.rate_hz) + " Hz by an integer (got " +
                          fmt(c.simulation.output_rate_hz) + " Hz)");
  const double n = c.simulation.duration * c.controller.rate_hz;
  if (!near_integer(n, 1e-9) || n < 1)
    throw ConfigError("simulation.duration", "must be a whole number of controller periods 1/" +
                                                 fmt(c.controller.rate_hz) + " s (got " + fmt(c.simulation.duration) + " s)");
  // A start outside the divergence limits would end at t = 0 with nothing flown or judged.
  const InitialStateConfig& s0 = c.initial_state;
  const DivergenceLimits& lim = c.simulation.divergence;
  const std::tuple<const char*, double, const char*, double> starts[] = {
      {"initial_state.position", s0.position_W.norm(), "max_position", lim.max_position},
      {"initial_state.velocity", s0.velocity_W.norm(), "max_velocity", lim.max_velocity},
      {"initial_state.body_rate", s0.body_rate_B.norm(), "max_body_rate", lim.max_body_rate}};
  for (const auto& [path, norm, limit, value] : starts)
    if (norm > value)
      throw ConfigError(path, "norm " + fmt(norm) + " is outside simulation.divergence." + limit + " = " + fmt(value) +
                                  ": the flight would end diverged at t = 0");
  root.finish();
  return c;
}

std::string read_text_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError("", "cannot read: is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("", std::string("cannot read: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ConfigError("", "cannot read " + path);
  return ss.str();
}

Config load_config(const std::string& path) { return parse_config(load_config_document(path), path); }

json load_config_document(const std::string& path) {
  json doc = parse_json_text(read_text_file(path));
  // "vehicle": "FILE" includes a vehicle section from a file (path relative to this config).
  if (doc.is_object() && doc.contains("vehicle") && doc["vehicle"].is_string()) {
    namespace fs = std::filesystem;
    const fs::path inc = fs::path(path).parent_path() / doc["vehicle"].get<std::string>();
    json v;
    try {
      v = parse_json_text(read_text_file(inc.string()));
    } catch (const ConfigError& e) {
      throw ConfigError("vehicle", "included file " + inc.string() + ": " + e.what());
    }
    // Moved, not copied: copying a json value recurses, and a deeply nested file would overflow the stack.
    json& included = v.contains("vehicle") ? v["vehicle"] : v;
    doc["vehicle"] = std::move(included);
  }
  return doc;
}

namespace {
}  // namespace

json to_json(const IntegratorConfig& ic) {
  if (ic.type != IntegratorConfig::Type::Cvode) return {{"type", "rk4"}, {"substeps", ic.rk4_substeps}};
  const auto& cv = ic.cvode;
  json integ = {{"type", "cvode"},
                {"method", cv.method == sim::CvodeSettings::Method::Adams ? "adams" : "bdf"},
                {"rtol", cv.rtol},
                {"atol", cv.atol},
                {"max_steps_per_period", cv.max_steps_per_period},
                {"initial_step", cv.initial_step},
                {"max_order", cv.max_order},
                {"vector", cv.fixed_length_vector ? "fixed" : "serial"},
                {"nonlinear_conv_coef", cv.nonlinear_conv_coef},
                {"eta_max_early_step", cv.eta_max_early_step}};
  if (cv.method == sim::CvodeSettings::Method::Bdf)
    integ["jacobian"] = cv.analytic_jacobian ? "analytic" : "difference_quotient";
  return integ;
}

json to_json(const Config& c) {
  json j;
  const auto& v = c.vehicle;
  j["vehicle"] = {{"mass", v.mass},
                  {"inertia", json_array(v.inertia)},
                  {"gravity", v.gravity},
                  {"arm_length", v.arm_length},
                  {"thrust_coefficient", v.thrust_coefficient},
                  {"torque_coefficient", v.torque_coefficient},
                  {"rotor_inertia", v.rotor_inertia}};
  if (v.max_rotor_speed > 0) j["vehicle"]["max_rotor_speed"] = v.max_rotor_speed;
  // Written only when on: with ideal rotors the resolved config (and every report) is as before.
  if (v.rotor_dynamics.enabled)
    j["vehicle"]["rotor_dynamics"] = {{"enabled", true},
                                      {"time_constant_up", v.rotor_dynamics.time_constant_up},
                                      {"time_constant_down", v.rotor_dynamics.time_constant_down}};
  const auto& s = c.initial_state;
  j["initial_state"] = {{"position", json_array(s.position_W)},
                        {"velocity", json_array(s.velocity_W)},
                        {"body_rate", json_array(s.body_rate_B)},
                        {"attitude", {{"quaternion", json_array(math::to_wxyz(s.attitude_WB))}}}};
  const auto& sim = c.simulation;
  j["simulation"] = {{"duration", sim.duration},
                     {"output_rate_hz", sim.output_rate_hz},
                     {"integrator", to_json(sim.integrator)},
                     {"divergence",
                      {{"max_position", sim.divergence.max_position},
                       {"max_velocity", sim.divergence.max_velocity},
                       {"max_body_rate", sim.divergence.max_body_rate}}},
                     {"max_total_steps", sim.max_total_steps}};
  const auto& ctl = c.controller;
  const auto actuator_name = [](control::Actuator a) { return a == control::Actuator::Ideal ? "ideal" : "saturated"; };
  if (ctl.type == ControllerConfig::Type::OpenLoop) {
    j["controller"] = {{"type", "open_loop"}, {"rate_hz", ctl.rate_hz}, {"rotor_speeds", json_array(ctl.rotor_speeds)}};
  }
  if (ctl.type == ControllerConfig::Type::Lee)
    j["controller"] = {{"type", "lee"},       {"rate_hz", ctl.rate_hz}, {"k_x", ctl.lee.k_x},
                       {"k_v", ctl.lee.k_v},  {"k_R", ctl.lee.k_R},     {"k_Omega", ctl.lee.k_Omega},
                       {"actuator", actuator_name(ctl.lee.actuator)}};
  if (ctl.type == ControllerConfig::Type::Px4) {
    control::Px4Params p = ctl.px4;
    json k = {{"type", "px4"}, {"rate_hz", ctl.rate_hz}, {"actuator", actuator_name(p.actuator)},
              {"MPC_TILTMAX_AIR", p.position.tilt_max / kRadPerDeg}};
    for (const Px4Key& key : kPx4Keys) k[key.name] = *key.field(p);
    j["controller"] = k;
  }
  if (ctl.type == ControllerConfig::Type::Kang) {
    const auto& k = ctl.kang;
    const char* mode = k.attitude_mode == control::AttitudeMode::Transport ? "transport"
                       : k.attitude_mode == control::AttitudeMode::Explicit ? "explicit"
                                                                            : "paper";
    j["controller"] = {{"type", "kang"},
                       {"rate_hz", ctl.rate_hz},
                       {"attitude_mode", mode},
                       {"K_v", json_array(k.K_v)},
                       {"K_x", json_array(k.K_x)},
                       {"K_i", json_array(k.K_i)},
                       {"k_q", k.k_q},
                       {"K_omega", json_array(k.K_omega)},
                       {"lambda_q", k.lambda_q},
                       {"lambda_u", k.lambda_u},
                       {"k_psi", k.k_psi},
                       {"actuator", k.actuator == control::Actuator::Ideal ? "ideal" : "saturated"}};
  }
  if (ctl.type != ControllerConfig::Type::OpenLoop) {
    json r;
    std::visit(
        [&](const auto& g) {
          using G = std::decay_t<decltype(g)>;
          if constexpr (std::is_same_v<G, control::HoverReference>) {
            r = {{"type", "hover"}, {"position", json_array(g.position)}};
          } else if constexpr (std::is_same_v<G, control::VelocityStepsReference>) {
            json levels = json::array();
            for (const auto& l : g.levels) levels.push_back(json_array(l));
            r = {{"type", "velocity_steps"}, {"start_position", json_array(g.x0)}, {"levels", levels},
                 {"switch_times", g.switch_times}, {"rise_time", g.rise_time}};
          } else if constexpr (std::is_same_v<G, control::SineVelocityReference>) {
            r = {{"type", "sine_velocity"}, {"start_position", json_array(g.x0)}, {"amplitude", json_array(g.amplitude)},
                 {"frequency_hz", g.frequency_hz}, {"phase_rad", g.phase_rad}};
          } else {
            r = {{"type", "circle"}, {"start_position", json_array(g.x0)}, {"radius", g.radius},
                 {"angular_rate", g.angular_rate}};
          }
        },
        c.reference.position());
    r["heading"] = {{"psi0", c.reference.heading().psi0}, {"rate", c.reference.heading().rate}};
    r["dt_shaping"] = {{"enabled", c.dt_shaping.enabled}, {"a", c.dt_shaping.a}, {"s0", c.dt_shaping.s0},
                       {"rate_matched", c.dt_shaping.rate_matched}};
    j["reference"] = r;
  }
  const auto& ck = c.checks;
  json q = json::array();
  for (int i = 0; i < ck.lyapunov_Q.rows(); ++i) {
    json row = json::array();
    for (int k = 0; k < ck.lyapunov_Q.cols(); ++k) row.push_back(ck.lyapunov_Q(i, k));
    q.push_back(row);
  }
  j["checks"] = {{"min_ud_norm", ck.min_ud_norm},
                 {"min_qtilde0", ck.min_qtilde0},
                 {"min_decay_rate", ck.min_decay_rate},
                 {"min_fit_r_squared", ck.min_fit_r_squared},
                 {"lyapunov_floor", ck.lyapunov_floor},
                 {"decay_envelope_factor", ck.decay_envelope_factor},
                 {"lyapunov_rise_tolerance", ck.lyapunov_rise_tolerance},
                 {"envelope_tolerance", ck.envelope_tolerance},
                 {"converged_position", ck.converged_position},
                 {"converged_velocity", ck.converged_velocity},
                 {"converged_attitude_deg", ck.converged_attitude_deg},
                 {"converged_body_rate", ck.converged_body_rate}};
  if (ck.lyapunov_Q.size() > 0) j["checks"]["lyapunov_Q"] = q;
  // Recorded only when set, so configs that do not use them resolve (and hash) as before.
  if (!std::isnan(ck.omega_bound_min_ud_norm)) j["checks"]["omega_bound_min_ud_norm"] = ck.omega_bound_min_ud_norm;
  if (!std::isnan(ck.omega_bound_min_qtilde0)) j["checks"]["omega_bound_min_qtilde0"] = ck.omega_bound_min_qtilde0;
  return j;
}

}  // namespace quadsim::io
