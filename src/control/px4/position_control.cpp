// PX4 PositionControl (mc_pos_control/PositionControl/PositionControl.cpp) and the ControlMath helpers it
// uses (constrainXY, limitTilt), written in quadsim's z-up frame — see the header for the conversion.
#include "quadsim/control/px4/position_control.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadsim::control::px4 {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kFltEpsilon = 1.1920929e-7;  // PX4 compares in float; kept for its corner-case thresholds
}  // namespace

Eigen::Vector2d constrain_xy(const Eigen::Vector2d& v0, const Eigen::Vector2d& v1, double max) {
  // ControlMath::constrainXY, branch for branch.
  if (max >= 0.0 && (v0 + v1).squaredNorm() <= max * max) return v0 + v1;  // ‖v0 + v1‖ ≤ max
  if (v0.norm() >= max) return v0.normalized() * max;
  if ((v1 - v0).norm() < 0.001) return v0.normalized() * max;
  if (v0.norm() < 0.001) return v1.normalized() * max;
  // v0 + s·u1 on the circle of radius max, s > 0: s = −m + sqrt(m² − c), m = u1·v0, c = |v0|² − max².
  const Eigen::Vector2d u1 = v1.normalized();
  const double m = u1.dot(v0);
  const double c = v0.squaredNorm() - max * max;
  const double s = -m + std::sqrt(m * m - c);
  return v0 + u1 * s;
}

namespace {

/// limitTilt's rotation once the angle is known to exceed the limit: body ← cos·world + sin·rejection.
void tilt_to_limit(Eigen::Vector3d& body, const Eigen::Vector3d& world, double dot, double cos_max,
                   double sin_max) {
  Eigen::Vector3d rejection = body - dot * world;
  if (rejection.squaredNorm() < kFltEpsilon) rejection.x() = 1.0;  // exactly parallel: PX4 picks x
  body = cos_max * world + sin_max * rejection.normalized();
}

}  // namespace

bool limit_tilt(Eigen::Vector3d& body, const Eigen::Vector3d& world, double max_angle) {
  // ControlMath::limitTilt. PX4 calls it with (down-pointing body axis, NED down); the negated pair
  // (thrust direction, W up) has the same angle and rotation, so the call is unchanged in W.
  const double dot = std::clamp(body.dot(world), -1.0, 1.0);
  const double angle = std::acos(dot);
  if (!(angle > max_angle)) return false;
  tilt_to_limit(body, world, dot, std::cos(max_angle), std::sin(max_angle));
  return true;
}

bool limit_tilt(Eigen::Vector3d& body, const Eigen::Vector3d& world, const TiltLimit& limit) {
  if (!limit.by_cosine) return limit_tilt(body, world, limit.max_angle);
  // acos is decreasing on [−1, 1], so acos(dot) > θ ⇔ dot < cos θ for θ ∈ [0, π): no acos per sample.
  const double dot = std::clamp(body.dot(world), -1.0, 1.0);
  if (!(dot < limit.cos_max)) return false;
  tilt_to_limit(body, world, dot, limit.cos_max, limit.sin_max);
  return true;
}

TiltLimit::TiltLimit(double angle)
    : max_angle(angle),
      cos_max(std::cos(angle)),
      sin_max(std::sin(angle)),
      by_cosine(angle >= 0.0 && angle < kPi) {}

PositionControl::PositionControl(const PositionControlParams& params, double period) : p_(params), dt_(period) {
  if (!(period > 0.0)) throw std::invalid_argument("px4 position control: period must be > 0");
  if (!(p_.vel_p.x() > 0.0)) throw std::invalid_argument("px4 position control: vel_p.x must be > 0 (anti-windup gain 2/P)");
  if (!(p_.thrust_max > 0.0)) throw std::invalid_argument("px4 position control: thrust_max must be > 0");
  // BlockLowPass::update: state ← a·input + (1 − a)·state, a = b/(1 + b), b = 2π f_c dt. f_c ≤ 0 passes through.
  const double b = 2.0 * kPi * p_.vel_deriv_cutoff_hz * dt_;
  deriv_alpha_ = p_.vel_deriv_cutoff_hz > 0.0 ? b / (1.0 + b) : 1.0;
  // PositionControl::setThrustLimits keeps a minimal thrust "to infer the direction": PX4 floors the
  // normalised MPC_THR_MIN at 1e-3; with normalised 1 = MPC_THR_MAX here, that is 1e-3·u_max.
  thrust_min_ = std::max(p_.thrust_min, 1e-3 * p_.thrust_max);
  tilt_ = TiltLimit(p_.tilt_max);
  // update()'s square-root-free thrust (g > 0, so dir_z > 0: a limit with cos θ ≤ 0 never acts).
  fast_thrust_ = tilt_.by_cosine && p_.gravity > 0.0;
  tilt_cos2_ = tilt_.cos_max > 0.0 ? tilt_.cos_max * tilt_.cos_max : 0.0;
  inv_g_ = 1.0 / p_.gravity;
  thrust_min_g2_ = thrust_min_ * thrust_min_ * p_.gravity * p_.gravity;
}

PositionControlState PositionControl::initial_state(const Eigen::Vector3d& v0_W) const {
  PositionControlState s;
  s.v_prev_W = v0_W;  // BlockDerivative's first update outputs 0: (v0 − v0)/dt low-passed from 0
  return s;
}

void PositionControl::update(const PositionSetpoint& sp, const Eigen::Vector3d& x_W, const Eigen::Vector3d& v_W,
                             PositionControlState& state, PositionControlOutput& out) const {
  out = PositionControlOutput{};
  const double g = p_.gravity;

  // --- _positionControl(): P on position plus the velocity feed-forward, then the velocity limits.
  const Eigen::Vector3d vel_sp_position = (sp.x_W - x_W).cwiseProduct(p_.pos_p);
  Eigen::Vector3d v_sp = sp.v_W + vel_sp_position;
  const Eigen::Vector2d v_xy = constrain_xy(vel_sp_position.head<2>(), sp.v_W.head<2>(), p_.vel_max_xy);
  out.vel_xy_limited = (v_xy - v_sp.head<2>()).squaredNorm() > 1e-24;  // ‖·‖ > 1e-12
  v_sp.head<2>() = v_xy;
  // PX4 (NED): vz ∈ [−up, down]; z up: vz ∈ [−down, up].
  const double vz = std::clamp(v_sp.z(), -p_.vel_max_down, p_.vel_max_up);
  out.vel_z_limited = vz != v_sp.z();
  v_sp.z() = vz;

  // --- MulticopterPositionControl::set_vehicle_states: BlockDerivative of the velocity (MPC_VELD_LP).
  state.accel_lp_W = deriv_alpha_ * ((v_W - state.v_prev_W) / dt_) + (1.0 - deriv_alpha_) * state.accel_lp_W;
  state.v_prev_W = v_W;
  out.accel_W = state.accel_lp_W;

  // --- _velocityControl(dt): PID in acceleration units, D on the measured velocity derivative.
  Eigen::Vector3d vel_error = v_sp - v_W;
  const Eigen::Vector3d acc_sp_velocity =
      vel_error.cwiseProduct(p_.vel_p) + state.vel_int_W - out.accel_W.cwiseProduct(p_.vel_d);
  const Eigen::Vector3d a_sp = sp.a_W + acc_sp_velocity;

  // --- _accelerationControl(): thrust direction assumes g vertically (MPC_ACC_DECOUPLE = 1).
  // Hover thrust produces g (exact here): vertical specific thrust a_z + g, projected on the *planned*
  // thrust direction (PX4: "Project thrust to planned body attitude"), at least MPC_THR_MIN.
  // With dir = ã/‖ã‖, ã = (a_x, a_y, g), and neither limit acting, u = dir (a_z + g)/dir_z = ã (a_z + g)/g:
  // no square root or division on the way to u. The two limit tests, dir_z ≥ cos θ and
  // (a_z + g)/dir_z ≥ u_min, are made in squares; when either acts (or for NaN), PX4's steps as written.
  const Eigen::Vector3d a_dir(a_sp.x(), a_sp.y(), g);
  const double a_dir2 = a_dir.squaredNorm(), a_zg = a_sp.z() + g;
  Eigen::Vector3d u;
  if (fast_thrust_ && g * g >= tilt_cos2_ * a_dir2 && a_zg > 0.0 && a_zg * a_zg * a_dir2 >= thrust_min_g2_) {
    const double k = a_zg * inv_g_;
    u = Eigen::Vector3d(a_sp.x() * k, a_sp.y() * k, a_zg);
  } else {
    Eigen::Vector3d dir = a_dir.normalized();
    out.tilt_limited = limit_tilt(dir, Eigen::Vector3d::UnitZ(), tilt_);
    double collective = a_zg / dir.z();
    if (collective < thrust_min_) {  // PX4: min(collective_ned, −_lim_thr_min); also catches a vanishing thrust
      collective = thrust_min_;
      out.thrust_min_limited = true;
    }
    u = dir * collective;
  }

  // Vertical anti-windup: stop integrating when the vertical thrust is at a limit and the error pushes
  // further into it (PX4 NED: thr_z ≥ −thr_min && e_z ≥ 0, or thr_z ≤ −thr_max && e_z ≤ 0).
  if ((u.z() <= thrust_min_ && vel_error.z() <= 0.0) || (u.z() >= p_.thrust_max && vel_error.z() >= 0.0))
    vel_error.z() = 0.0;

  // Prioritise vertical control while keeping a horizontal margin. PX4's
  //   allocated_xy = min(‖u_xy‖, margin), u_z_max = sqrt(max(u_max² − allocated_xy², 0)),
  //   u_z ← min(u_z, u_z_max), u_xy_max = sqrt(max(u_max² − u_z², 0)), ‖u_xy‖ ≤ u_xy_max,
  // compared in squares (all norms are ≥ 0): the square roots are taken only when a limit acts.
  const Eigen::Vector2d u_xy = u.head<2>();
  const double u_xy_norm2 = u_xy.squaredNorm();
  const double u_max2 = p_.thrust_max * p_.thrust_max;
  const double margin = p_.thrust_xy_margin, margin2 = margin * margin;
  const double allocated_xy2 = margin >= 0.0 ? std::min(u_xy_norm2, margin2) : margin2;
  const double u_z_max2 = std::max(u_max2 - allocated_xy2, 0.0);
  if (u.z() > 0.0 && u.z() * u.z() > u_z_max2) {  // u_z > u_z_max
    u.z() = std::sqrt(u_z_max2);
    out.thrust_z_limited = true;
  }
  const double u_xy_max2 = std::max(u_max2 - u.z() * u.z(), 0.0);
  if (u_xy_norm2 > u_xy_max2) {  // ‖u_xy‖ > u_xy_max
    u.head<2>() = u_xy / std::sqrt(u_xy_norm2) * std::sqrt(u_xy_max2);
    out.thrust_xy_limited = true;
  }

  // Horizontal tracking anti-windup: PX4 converts the limited thrust back to an acceleration with
  // g/thr_hover; in specific thrust that factor is 1.
  const double arw_gain = 2.0 / p_.vel_p.x();
  vel_error.head<2>() -= arw_gain * (a_sp.head<2>() - u.head<2>());

  // Integral, then |∫_z| ≤ g ("limit thrust integral").
  state.vel_int_W += vel_error.cwiseProduct(p_.vel_i) * dt_;
  if (std::abs(state.vel_int_W.z()) > g) {
    state.vel_int_W.z() = std::copysign(g, state.vel_int_W.z());
    out.int_z_clamped = true;
  }

  out.v_sp_W = v_sp;
  out.a_sp_W = a_sp;
  out.u_W = u;
}

}  // namespace quadsim::control::px4
