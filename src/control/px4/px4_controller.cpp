// The PX4-style cascade (see px4_controller.hpp for the steps, the torque scaling and the thrust limits).
#include "quadsim/control/px4/px4_controller.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadsim::control {

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

/// Maximum collective thrust [N]: 4 b Ω_max², or 2 m g (MPC_THR_HOVER = 0.5) without a rotor limit.
double max_thrust(const model::VehicleParams& v) {
  if (v.max_rotor_speed > 0.0) return 4.0 * v.thrust_coefficient * v.max_rotor_speed * v.max_rotor_speed;
  return 2.0 * v.mass * v.gravity;
}

void require(bool ok, const char* field, const char* what) {
  if (!ok) {
    std::ostringstream m;
    m << "px4 controller: " << field << " " << what;
    throw std::invalid_argument(m.str());
  }
}

bool finite_nonneg(const Eigen::Vector3d& v) { return v.allFinite() && (v.array() >= 0.0).all(); }

}  // namespace

Px4Params Px4Params::defaults_for(const model::VehicleParams& v) {
  Px4Params p;  // the part structs default to PX4's parameter defaults
  const double f_max = max_thrust(v);
  const double u_full = f_max / v.mass;  // specific thrust of normalised thrust 1 [m/s²]
  p.position.thrust_min = 0.12 * u_full;       // MPC_THR_MIN
  p.position.thrust_max = 1.0 * u_full;        // MPC_THR_MAX
  p.position.thrust_xy_margin = 0.3 * u_full;  // MPC_THR_XY_MARG
  p.position.gravity = v.gravity;
  p.position.tilt_max = 45.0 * kDeg;           // MPC_TILTMAX_AIR
  p.attitude.rate_max = Eigen::Vector3d(220.0, 220.0, 200.0) * kDeg;  // MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX
  // Allocator normalisation (header): rotor output 1 = b Ω_max² = f_max / 4.
  const double rotor_max = f_max / 4.0;
  const double kappa_over_b = v.torque_coefficient / v.thrust_coefficient;
  p.torque_scale_B = Eigen::Vector3d(2.0 * v.arm_length * rotor_max, 2.0 * v.arm_length * rotor_max,
                                     4.0 * kappa_over_b * rotor_max);
  return p;
}

void Px4Params::validate() const {
  const auto& q = position;
  require(finite_nonneg(q.pos_p) && finite_nonneg(q.vel_p) && finite_nonneg(q.vel_i) && finite_nonneg(q.vel_d),
          "position gains", "must be finite and >= 0");
  require(q.vel_p.x() > 0.0, "position.vel_p.x", "must be > 0 (anti-windup gain 2/P)");
  require(q.vel_max_xy >= 0.0 && q.vel_max_up >= 0.0 && q.vel_max_down >= 0.0, "position velocity limits",
          "must be >= 0");
  require(q.tilt_max > 0.0 && q.tilt_max < 0.5 * 3.14159265358979323846, "position.tilt_max", "must be in (0, pi/2)");
  require(q.thrust_max > 0.0 && q.thrust_min >= 0.0 && q.thrust_min < q.thrust_max, "position thrust limits",
          "need 0 <= thrust_min < thrust_max");
  require(q.thrust_xy_margin >= 0.0 && q.gravity > 0.0, "position.thrust_xy_margin/gravity", "must be >= 0 / > 0");
  require(finite_nonneg(attitude.p) && finite_nonneg(attitude.rate_max), "attitude gains", "must be finite and >= 0");
  require(attitude.yaw_weight >= 0.0 && attitude.yaw_weight <= 1.0, "attitude.yaw_weight", "must be in [0, 1]");
  require(finite_nonneg(rate.p) && finite_nonneg(rate.i) && finite_nonneg(rate.d) && finite_nonneg(rate.int_lim) &&
              rate.ff.allFinite(),
          "rate gains", "must be finite and >= 0");
  require(torque_scale_B.allFinite() && (torque_scale_B.array() > 0.0).all(), "torque_scale_B", "must be > 0");
}

Px4Controller::Px4Controller(const model::VehicleParams& vehicle, const Px4Params& params, Reference reference,
                             double period)
    : vehicle_(vehicle),
      mixer_(vehicle),
      params_((params.validate(), params)),
      reference_(std::move(reference)),
      T_(period),
      position_(params.position, period),
      attitude_(params.attitude),
      rate_(params.rate, period) {
  require(vehicle.mass > 0.0, "vehicle.mass", "must be > 0");
}

Px4Controller::State Px4Controller::initial_state(const model::StateVector& x0, double /*t0*/) const {
  State s;
  s.position = position_.initial_state(model::velocity_W(x0));
  s.rate = rate_.initial_state(model::body_rate_B(x0));
  return s;
}

void Px4Controller::compute(double t, const model::StateVector& x, State& state, Px4Terms& terms) const {
  compute(t, x, math::normalized(model::attitude_WB(x)), state, terms, true);
}

void Px4Controller::compute(double t, const model::StateVector& x, const math::Quat& q_WB, State& state,
                            Px4Terms& terms, bool attitude_terms) const {
  const Eigen::Vector3d x_W = model::position_W(x);
  const Eigen::Vector3d v_W = model::velocity_W(x);
  const Eigen::Vector3d w_B = model::body_rate_B(x);

  // 1. Trajectory setpoint.
  terms.desired = reference_.evaluate(t);
  const px4::PositionSetpoint sp{terms.desired.x, terms.desired.v, terms.desired.a};

  // 2. Position and velocity loops → u_W [m/s²].
  position_.update(sp, x_W, v_W, state.position, terms.position);
  const Eigen::Vector3d& u_W = terms.position.u_W;

  // 3.–4. Attitude setpoint and attitude P (tilt prioritised) with the yaw-rate feed-forward, in one call
  // (the rate setpoint is computed from u_W without waiting for q_sp), and the collective thrust. PX4
  // tests ‖T‖² < FLT_EPSILON on the normalised thrust; here u is normalised by the specific thrust of
  // normalised 1 (u_max = MPC_THR_MAX·f_max/m).
  terms.w_sp_B = attitude_.update(q_WB, u_W, terms.desired.psi, terms.desired.psi_dot, params_.position.thrust_max,
                                  terms.attitude_sp, attitude_terms ? &terms.attitude : nullptr);
  terms.f_t = vehicle_.mass * u_W.norm();

  // 5.–6. Rate PID → normalised torque → N m.
  const Eigen::Vector3d c = rate_.update(w_B, terms.w_sp_B, state.rate, &terms.rate);
  terms.tau_B = params_.torque_scale_B.cwiseProduct(c);
}

bool Px4Controller::update(double t, const model::StateVector& x, State& state, ControlOutput& out,
                           Diagnostics& diag) const {
  const math::Quat q_WB = math::normalized(model::attitude_WB(x));
  Px4Terms terms;
  compute(t, x, q_WB, state, terms, false);
  actuate(vehicle_, mixer_, params_.actuator, terms.f_t, terms.tau_B, out);

  // The allocator's saturation status for the next sample's integrator (RateControl::setSaturationStatus):
  // an axis is saturated positively if the plant receives less torque than commanded, negatively if more.
  for (int i = 0; i < 3; ++i) {
    const double cmd = terms.tau_B[i], got = out.plant.tau_B[i];
    const double tol = 1e-9 * (1.0 + std::abs(cmd));
    state.rate.sat_pos[i] = got < cmd - tol ? 1 : 0;
    state.rate.sat_neg[i] = got > cmd + tol ? 1 : 0;
  }
  ++state.k;

  diag = Diagnostics{};
  diag.has_tracking = true;
  diag.x_d_W = terms.desired.x;
  diag.v_d_W = terms.desired.v;
  diag.a_d_W = terms.desired.a;
  diag.j_d_W = terms.desired.j;
  diag.psi_d = terms.desired.psi;
  diag.u_d_W = terms.position.u_W;
  diag.ud_norm = terms.position.u_W.norm();
  // Full attitude error (tilt and yaw) against the unweighted setpoint, as a rotation with q0 ≥ 0.
  diag.attitude_error = px4::canonical(terms.attitude_sp.q_sp_WB.conjugate() * q_WB);
  diag.w_tilde_B = -terms.rate.rate_error_B;  // ω − ω_sp
  diag.rate_error = terms.rate.rate_error_B.norm();
  return true;
}

}  // namespace quadsim::control
