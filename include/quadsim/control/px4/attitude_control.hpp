// PX4-style attitude law: thrust vector → attitude setpoint, and the tilt-prioritised quaternion P law.
//
//  * body_z_to_attitude follows ControlMath::bodyzToAttitude (PX4-Autopilot
//    src/modules/mc_pos_control/PositionControl/ControlMath.cpp), called by
//    PositionControl::getAttitudeSetpoint → ControlMath::thrustToAttitude with −thr_sp, including PX4's
//    guard: a thrust vector with ‖·‖² < FLT_EPSILON has "no direction" and is replaced by a level one.
//  * AttitudeControl::update follows AttitudeControl::update (src/modules/mc_att_control/AttitudeControl/
//    AttitudeControl.cpp) in its classic form (PX4 v1.11–v1.15: setpoint used directly, yaw-rate
//    feed-forward R^T e_z ψ̇, per-axis rate limits MC_*RATE_MAX), after Brescianini, Hehn & D'Andrea,
//    "Nonlinear quadrocopter attitude control", ETH Zürich technical report, 2013: the setpoint is split
//    as q_sp = q_red ⊗ q_yaw, q_red the shortest rotation taking the current body z axis to the desired
//    one (the "reduced attitude", §3.1), q_yaw a rotation about body z (§3.2); the yaw part is scaled by the
//    weight w = MC_YAW_WEIGHT (its angle multiplied by w), and the rate setpoint is
//    ω_sp = 2 K ⊙ sgn(q_e0) q_e,vec with q_e = q⁻¹ ⊗ q_sp,weighted (the quaternion P law of §3). The yaw
//    gain is divided by w (AttitudeControl::setProportionalGain) so that a small pure yaw error still
//    gets MC_YAW_P. (Equation numbers of the report could not be checked here; sections are cited.)
//
// Frames. PX4: world NED, body FRD, thrust along −z_B. quadsim: W z up, body z along the thrust. The map
// C = diag(1, −1, −1) relates both world and body frames (R_PX4 = C R C, q_PX4 = c ⊗ q ⊗ c*, c = [0; e_x],
// ω_PX4 = C ω); the law is built from products, inverses, body z axes and a shortest arc, all
// equivariant under C, and the gains are diagonal, so it is written unchanged in quadsim's frames with
// "dcm_z" = body z = thrust direction. In bodyzToAttitude PX4's body_z = −thrust direction maps to
// +thrust direction, ψ_PX4 (about down) = −ψ (about up) so y_C = (−sin ψ, cos ψ, 0) keeps its form, the
// inverted test body_z(2) < 0 becomes b3_z < 0, and the "X down" fallback (0, 0, 1)_NED becomes (0, 0, −1).
#pragma once

#include <Eigen/Dense>

#include "quadsim/math/quaternion.hpp"

namespace quadsim::control::px4 {

/// Result of body_z_to_attitude.
struct AttitudeSetpoint {
  math::Quat q_sp_WB = math::Quat::Identity();  ///< desired attitude (body → W), PX4 att_sp.q_d
  bool zero_thrust_guard = false;  ///< ‖u‖² < FLT_EPSILON: PX4's "no direction, set safe level value"
  bool horizontal_thrust = false;  ///< |b3_z| < 1e-6: PX4 sets x_B down, the heading is not used
};

/// ControlMath::bodyzToAttitude in W: desired body z from the thrust vector u_W [any unit; PX4 tests
/// ‖u‖² < FLT_EPSILON in normalised thrust, here u is normalised by `thrust_unit` (default 1)], heading
/// ψ_sp [rad] about W z. Never fails; the output is always a finite unit quaternion for finite inputs.
AttitudeSetpoint body_z_to_attitude(const Eigen::Vector3d& u_W, double psi_sp, double thrust_unit = 1.0);

/// matrix::Quaternion(src, dst): the shortest rotation taking src to dst, with PX4's 180° corner case.
math::Quat shortest_arc(const Eigen::Vector3d& src, const Eigen::Vector3d& dst);

/// matrix::Quaternion::canonical(): the sign of q whose first non-negligible component is positive.
math::Quat canonical(const math::Quat& q);

/// PX4's yaw-weighted setpoint rotation Quatf(cos(w·acos(q0)), 0, 0, sin(w·asin(q3))) for the yaw
/// rotation q_mix = [q0; ~0; ~0; q3] (canonical), with q0, q3 clamped to [−1, 1]. Evaluated as
/// [cos wφ; 0; 0; sin wφ], φ = atan2(q3, q0), when q0 ≥ 0 (equal there for a unit q_mix), and by PX4's
/// formula otherwise.
math::Quat weighted_yaw(const math::Quat& q_mix, double w);

/// sin and cos of (w/2)·atan t for |t| ≤ kMaxT by their Taylor series in t (within 3·2⁻⁵³ relative): the
/// weighted yaw w φ of a yaw error 2φ = atan t, for small yaw errors, without atan2, sin and cos.
class WeightedYawSeries {
 public:
  static constexpr double kMaxT = 1.0 / 32;
  explicit WeightedYawSeries(double w);
  void eval(double t, double& s, double& c) const;

 private:
  static constexpr int kTerms = 6;
  double c_[kTerms + 1];  ///< cos = Σ c_[j] t^{2j}
  double s_[kTerms];      ///< sin = t Σ s_[j] t^{2j}
};

/// Gains and limits of the attitude loop.
struct AttitudeControlParams {
  Eigen::Vector3d p{6.5, 6.5, 2.8};  ///< MC_ROLL_P, MC_PITCH_P, MC_YAW_P [1/s]
  double yaw_weight = 0.4;            ///< MC_YAW_WEIGHT ∈ [0, 1]
  Eigen::Vector3d rate_max{3.839724354387525, 3.839724354387525, 3.490658503988659};  ///< MC_ROLLRATE_MAX, MC_PITCHRATE_MAX (220°/s), MC_YAWRATE_MAX (200°/s) [rad/s]
};

/// Intermediates of one AttitudeControl::update, for tests and diagnostics.
struct AttitudeControlTerms {
  math::Quat q_red_WB = math::Quat::Identity();       ///< reduced (tilt-only) desired attitude
  math::Quat q_weighted_WB = math::Quat::Identity();  ///< q_red ⊗ q_yaw(w·angle): what the P law tracks
  Eigen::Vector3d e_B = Eigen::Vector3d::Zero();      ///< 2 canonical(q⁻¹ ⊗ q_weighted).vec
  bool antiparallel = false;  ///< body z opposite to the desired one: PX4 uses the full setpoint
  bool rate_limited = false;  ///< a component hit MC_*RATE_MAX
};

/// The tilt-prioritised quaternion P law. Holds parameters only.
class AttitudeControl {
 public:
  explicit AttitudeControl(const AttitudeControlParams& params);

  /// Body-rate setpoint ω_sp,B [rad/s] for the attitude q_WB, setpoint q_sp_WB and yaw-rate
  /// feed-forward ψ̇_sp [rad/s] about W z. Sign-invariant in q and q_sp. `terms` may be null.
  Eigen::Vector3d update(const math::Quat& q_WB, const math::Quat& q_sp_WB, double yawspeed_sp,
                         AttitudeControlTerms* terms = nullptr) const;

  /// body_z_to_attitude(u_W, psi_sp, thrust_unit) into `sp`, then update(q_WB, sp.q_sp_WB, yawspeed_sp, terms):
  /// the same results to rounding, with ω_sp computed from u_W without the setpoint quaternion (shorter
  /// dependency chain; see the .cpp). `terms` may be null.
  Eigen::Vector3d update(const math::Quat& q_WB, const Eigen::Vector3d& u_W, double psi_sp, double yawspeed_sp,
                         double thrust_unit, AttitudeSetpoint& sp, AttitudeControlTerms* terms = nullptr) const;

  const AttitudeControlParams& params() const { return p_; }

 private:
  /// K ⊙ e_B plus the yaw-rate feed-forward, rate-limited; fills `terms` if not null.
  Eigen::Vector3d rate_setpoint(const math::Quat& q, const Eigen::Vector3d& e_B, double yawspeed_sp,
                                const math::Quat& qd_red, const math::Quat& qd_w, bool antiparallel,
                                AttitudeControlTerms* terms) const;

  AttitudeControlParams p_;
  Eigen::Vector3d gain_;  ///< p with p_z / w (setProportionalGain)
  double yaw_w_;          ///< w clamped to [0, 1]
  double half_yaw_w_;     ///< w / 2
  WeightedYawSeries yaw_series_;  ///< sin, cos of (w/2) atan t
};

}  // namespace quadsim::control::px4
