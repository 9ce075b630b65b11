// PX4-style position → velocity → thrust-vector law (one sample).
//
// Follows PX4-Autopilot src/modules/mc_pos_control/PositionControl/PositionControl.cpp:
//   PositionControl::_positionControl()     P on position, feed-forward velocity, velocity limits
//                                           (ControlMath::constrainXY prioritises the P part over the
//                                           feed-forward in the horizontal plane)
//   PositionControl::_velocityControl(dt)   PID on velocity in acceleration units (gains *_ACC), D on the
//                                           measured velocity derivative, vertical anti-windup by clamping,
//                                           vertical priority with the horizontal margin MPC_THR_XY_MARG,
//                                           horizontal tracking anti-windup (Rundqwist 1990), |∫_z| ≤ g
//   PositionControl::_accelerationControl() thrust direction from (a_x, a_y, g) (MPC_ACC_DECOUPLE = 1),
//                                           ControlMath::limitTilt, vertical thrust projected on the
//                                           *planned* body z axis, clamped below by MPC_THR_MIN
// and MulticopterPositionControl::set_vehicle_states (the D input is BlockDerivative, a backward
// difference low-passed at MPC_VELD_LP).
//
// Frames. PX4 is NED (z down, body z down, thrust along −z_B). quadsim's W is z up and thrust acts along
// +z_B. The map C = diag(1, −1, −1) (a half turn about x) takes quadsim vectors to PX4 ones for both
// the world and the body frame; every PX4 formula here is equivariant under it, so it is written in W
// directly with these sign changes: PX4's vertical velocity clamp [−up, down] becomes [−down, up]; PX4's
// "body_z" = normalize(−a_x, −a_y, g) (a down-pointing axis) becomes the thrust direction
// normalize(a_x, a_y, g); PX4's thr_sp(2) ≥ −thr_min (too little upward thrust) becomes u_z ≤ u_min.
//
// Units. PX4 works with a normalised thrust T ∈ [0, 1] and maps accelerations to it with the hover thrust
// (T = a · thr_hover / g). quadsim flies the physical vehicle, so the thrust is a specific thrust
// u = f / m [m/s²] and the hover thrust is exactly g: PX4's "a_z·(h/g) − h" becomes "a_z + g" (z up).
// All limits below are specific thrusts; Px4Params::defaults_for converts PX4's fractions with the
// vehicle's maximum thrust.
#pragma once

#include <Eigen/Dense>

namespace quadsim::control::px4 {

/// Gains and limits of the translational loops. SI units; thrusts are per unit mass [m/s²].
struct PositionControlParams {
  Eigen::Vector3d pos_p{0.95, 0.95, 1.0};  ///< MPC_XY_P, MPC_XY_P, MPC_Z_P [1/s]
  Eigen::Vector3d vel_p{1.8, 1.8, 4.0};    ///< MPC_XY_VEL_P_ACC (×2), MPC_Z_VEL_P_ACC [1/s]
  Eigen::Vector3d vel_i{0.4, 0.4, 2.0};    ///< MPC_XY_VEL_I_ACC (×2), MPC_Z_VEL_I_ACC [1/s²]
  Eigen::Vector3d vel_d{0.2, 0.2, 0.0};    ///< MPC_XY_VEL_D_ACC (×2), MPC_Z_VEL_D_ACC [1]
  double vel_max_xy = 12.0;                ///< MPC_XY_VEL_MAX [m/s]
  double vel_max_up = 3.0;                 ///< MPC_Z_VEL_MAX_UP [m/s]
  double vel_max_down = 1.5;               ///< MPC_Z_VEL_MAX_DN [m/s]
  double tilt_max = 0.7853981633974483;    ///< MPC_TILTMAX_AIR [rad] (45°)
  double thrust_min = 0.0;                 ///< MPC_THR_MIN as specific thrust [m/s²] (floored, see .cpp)
  double thrust_max = 0.0;                 ///< MPC_THR_MAX as specific thrust [m/s²]
  double thrust_xy_margin = 0.0;           ///< MPC_THR_XY_MARG as specific thrust [m/s²]
  double vel_deriv_cutoff_hz = 5.0;        ///< MPC_VELD_LP: low-pass of the velocity derivative [Hz]
  double gravity = 9.806;                  ///< g [m/s²] (PX4: CONSTANTS_ONE_G; here the vehicle's g)
};

/// The trajectory setpoint (PX4 trajectory_setpoint: position, velocity and acceleration feed-forward), in W.
struct PositionSetpoint {
  Eigen::Vector3d x_W = Eigen::Vector3d::Zero();  ///< position [m]
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();  ///< velocity feed-forward [m/s]
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();  ///< acceleration feed-forward [m/s²]
};

/// Per-run memory of the translational loops.
struct PositionControlState {
  Eigen::Vector3d vel_int_W = Eigen::Vector3d::Zero();  ///< velocity integral (PX4 _vel_int) [m/s²]
  Eigen::Vector3d v_prev_W = Eigen::Vector3d::Zero();   ///< velocity at the previous sample [m/s]
  Eigen::Vector3d accel_lp_W = Eigen::Vector3d::Zero(); ///< low-passed velocity derivative [m/s²]
};

/// Everything one sample computes (setpoints after limits, and which limiting branch was taken).
struct PositionControlOutput {
  Eigen::Vector3d v_sp_W = Eigen::Vector3d::Zero();  ///< velocity setpoint after limits [m/s]
  Eigen::Vector3d a_sp_W = Eigen::Vector3d::Zero();  ///< acceleration setpoint (PID + feed-forward) [m/s²]
  Eigen::Vector3d accel_W = Eigen::Vector3d::Zero(); ///< filtered velocity derivative used by D [m/s²]
  Eigen::Vector3d u_W = Eigen::Vector3d::Zero();     ///< thrust vector per unit mass after limits [m/s²]
  bool vel_xy_limited = false;     ///< ‖v_sp,xy‖ clipped to MPC_XY_VEL_MAX
  bool vel_z_limited = false;      ///< v_sp,z clipped to [−MPC_Z_VEL_MAX_DN, MPC_Z_VEL_MAX_UP]
  bool tilt_limited = false;       ///< thrust direction clipped to MPC_TILTMAX_AIR
  bool thrust_min_limited = false; ///< collective thrust raised to MPC_THR_MIN (incl. a vanishing thrust)
  bool thrust_z_limited = false;   ///< vertical thrust cut to sqrt(u_max² − margin²)
  bool thrust_xy_limited = false;  ///< horizontal thrust cut to what u_max leaves
  bool int_z_clamped = false;      ///< |∫_z| clamped to g
};

/// ControlMath::constrainXY: v0 + v1 limited to norm `max`, keeping as much of v0 as possible.
Eigen::Vector2d constrain_xy(const Eigen::Vector2d& v0, const Eigen::Vector2d& v1, double max);

/// ControlMath::limitTilt: rotates unit `body` towards unit `world` until their angle is ≤ max_angle [rad].
/// Returns true if it rotated.
bool limit_tilt(Eigen::Vector3d& body, const Eigen::Vector3d& world, double max_angle);

/// A tilt limit with its cosine and sine computed once (PositionControl holds one).
struct TiltLimit {
  explicit TiltLimit(double angle);
  double max_angle;  ///< θ [rad]
  double cos_max;    ///< cos θ
  double sin_max;    ///< sin θ
  bool by_cosine;    ///< θ ∈ [0, π): the test acos(dot) > θ is dot < cos θ
};

/// limit_tilt with a precomputed limit: the same rotation, tested as dot < cos θ (no acos per call).
bool limit_tilt(Eigen::Vector3d& body, const Eigen::Vector3d& world, const TiltLimit& limit);

/// The translational cascade at a fixed sample period. Holds parameters only; update() is const and
/// allocates nothing.
class PositionControl {
 public:
  /// `period` [s] > 0.
  PositionControl(const PositionControlParams& params, double period);

  /// Memory for a flight that starts with velocity v0_W: zero integral, no derivative kick.
  PositionControlState initial_state(const Eigen::Vector3d& v0_W) const;

  /// One sample (PositionControl::update): setpoint, measured x_W [m], v_W [m/s]; updates `state`.
  void update(const PositionSetpoint& sp, const Eigen::Vector3d& x_W, const Eigen::Vector3d& v_W,
              PositionControlState& state, PositionControlOutput& out) const;

  const PositionControlParams& params() const { return p_; }

 private:
  PositionControlParams p_;
  double dt_;
  double deriv_alpha_;  ///< BlockLowPass coefficient b/(1+b), b = 2π f_c dt
  double thrust_min_;   ///< MPC_THR_MIN after PX4's floor (setThrustLimits)
  TiltLimit tilt_{0.0}; ///< MPC_TILTMAX_AIR with its cosine and sine
  bool fast_thrust_ = false;  ///< the thrust vector without square root applies (see update)
  double tilt_cos2_ = 0.0;    ///< cos²θ if cos θ > 0, else 0
  double inv_g_ = 0.0;        ///< 1/g
  double thrust_min_g2_ = 0.0;  ///< (u_min g)²
};

}  // namespace quadsim::control::px4
