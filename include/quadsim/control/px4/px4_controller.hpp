// The PX4-style cascade: position P → velocity PID → thrust vector → attitude setpoint → tilt-prioritised
// attitude P → body-rate PID → (f_t, τ_B) → inverse mixer and actuator.
//
// Per sample, all loops at the single period T (quadsim samples at 400 Hz; PX4 runs its loops at
// different rates, here one):
//   1. trajectory setpoint from the reference: x_r, v_r, a_r as position / velocity / acceleration
//      feed-forward, ψ_r and ψ̇_r as yaw and yawspeed setpoints (PX4 trajectory_setpoint);
//   2. px4::PositionControl (mc_pos_control PositionControl::update) → thrust vector per unit mass u_W;
//   3. px4::body_z_to_attitude (ControlMath::thrustToAttitude → bodyzToAttitude) → q_sp, and the
//      collective thrust f_t = m ‖u_W‖ (PX4 thrust_body = (0, 0, −‖thr_sp‖): the vertical demand is
//      projected on the *planned* body z axis inside PositionControl::_accelerationControl, not on the
//      current one — PX4 does not re-project on the measured attitude);
//   4. px4::AttitudeControl (mc_att_control AttitudeControl::update) → ω_sp,B;
//   5. px4::RateControl (rate_control RateControl::update) → normalised torque c ∈ ~[−1, 1]³;
//   6. τ_B = torque_scale_B ⊙ c, then control::actuate (inverse mixer, ideal or saturated actuator).
//
// Torque scaling (the one place PX4's normalised units meet the vehicle). PX4's control allocator
// (control_allocator/ControlAllocation/ControlAllocationPseudoInverse.cpp,
// updateControlAllocationMatrixScale + normalizeControlAllocationMatrix, MC_AIRMODE off) normalises the
// pseudo-inverse mix so that, for a quadrotor, a unit roll or pitch command changes the rotor outputs by
// ±1 on a pair (scale sqrt(max(‖mix_roll‖², ‖mix_pitch‖²)/(n/2))), a unit yaw command by ±1 on all four
// (scale max(mix_yaw)), and a unit thrust sets all outputs to 1. With outputs linear in rotor thrust
// (THR_MDL_FAC = 0) and the output 1 giving the rotor thrust b Ω_max², unit normalised torques are, for
// quadsim's "+" frame (and equally for an "x" frame of the same arm length),
//     τ_x,y = 2 l b Ω_max²,   τ_z = 4 κ Ω_max²                                       [N m].
// The closed-loop rate dynamics are then PX4's on this very airframe: J ω̇ = τ_scale ⊙ (P e + …), e.g.
// roll with the default vehicle (l = 0.225 m, b = 1.031e-5, Ω_max = 1250 rad/s, J_x = 0.0181 kg m²):
// τ_scale = 7.25 N m, P·τ_scale/J = 60 1/s, D·τ_scale/J = 1.20 (virtual inertia, made stable at 400 Hz by
// the 30 Hz D-term filter; tested). When the vehicle has no Ω_max (ideal actuator, Ω_max = 0), the
// maximum thrust is taken as 2 m g, i.e. PX4's default hover thrust MPC_THR_HOVER = 0.5.
// The same maximum thrust f_max converts PX4's thrust fractions: u_max = MPC_THR_MAX·f_max/m,
// u_min = MPC_THR_MIN·f_max/m, margin = MPC_THR_XY_MARG·f_max/m.
//
// The vanishing thrust vector: PX4 never aborts. PositionControl keeps at least MPC_THR_MIN along the
// planned direction (so a_sp = −g e_z yields u = u_min e_z, flagged thrust_min_limited), and
// bodyzToAttitude replaces a thrust vector with no direction by a level one (zero_thrust_guard).
// update() therefore always returns true.
//
// The object holds parameters only (VehicleParams and the Mixer by value: safe to copy, immutable);
// everything that changes during a flight lives in State. update() allocates nothing.
#pragma once

#include "quadsim/control/actuation.hpp"
#include "quadsim/control/controller.hpp"
#include "quadsim/control/px4/attitude_control.hpp"
#include "quadsim/control/px4/position_control.hpp"
#include "quadsim/control/px4/rate_control.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/model/state.hpp"
#include "quadsim/model/vehicle.hpp"

namespace quadsim::control {

/// Parameters of the cascade (PX4 parameter names on each field of the parts).
struct Px4Params {
  px4::PositionControlParams position;  ///< MPC_* gains and limits; thrusts per unit mass [m/s²]
  px4::AttitudeControlParams attitude;  ///< MC_ROLL_P, MC_PITCH_P, MC_YAW_P, MC_YAW_WEIGHT, MC_*RATE_MAX
  px4::RateControlParams rate;          ///< MC_*RATE_P/I/D/FF, MC_*_INT_LIM, IMU_DGYRO_CUTOFF
  Eigen::Vector3d torque_scale_B = Eigen::Vector3d::Ones();  ///< N m per unit normalised torque (header)
  Actuator actuator = Actuator::Ideal;

  /// PX4's defaults on vehicle v: outer loops unchanged (physical units), thrust fractions and the
  /// normalised torque converted with f_max = 4 b Ω_max² (2 m g if Ω_max = 0), see the file comment.
  static Px4Params defaults_for(const model::VehicleParams& v);

  /// Throws std::invalid_argument naming the first bad field.
  void validate() const;
};

/// Every intermediate of one sample (for tests, logs and the diagnostics).
struct Px4Terms {
  DesiredSignals desired;                  ///< reference at t
  px4::PositionControlOutput position;     ///< v_sp, a_sp, u_W and the limiting branches
  px4::AttitudeSetpoint attitude_sp;       ///< q_sp and the bodyzToAttitude guards
  px4::AttitudeControlTerms attitude;      ///< reduced / weighted setpoints
  Eigen::Vector3d w_sp_B = Eigen::Vector3d::Zero();     ///< body-rate setpoint [rad/s]
  px4::RateControlTerms rate;              ///< rate error, filtered ω̇, normalised torque
  Eigen::Vector3d tau_B = Eigen::Vector3d::Zero();      ///< commanded torque [N m]
  double f_t = 0.0;                        ///< commanded collective thrust [N]
};

/// The PX4-style cascade of the file comment: parameters only, immutable; per-flight memory (integrals,
/// derivative filters, saturation flags) in State. update() once per sample gives (f_t [N], τ_B [N m]) and the rotor speeds.
class Px4Controller {
 public:
  using Params = Px4Params;             ///< section `controller` with type "px4"
  using DiagnosticsType = Diagnostics;  ///< the generic diagnostics only

  /// Per-flight memory.
  struct State {
    px4::PositionControlState position;  ///< velocity integral, derivative filter
    px4::RateControlState rate;          ///< rate integral, D filter, allocator saturation flags
    long k = 0;                          ///< samples taken
  };

  /// `period` T [s] > 0. Throws std::invalid_argument if the parameters are invalid.
  Px4Controller(const model::VehicleParams& vehicle, const Px4Params& params, Reference reference, double period);
  /// The same from a flight's context (control/controller.hpp); the DT blend is Kang's and not used.
  Px4Controller(const ControllerContext& ctx, const Px4Params& params)
      : Px4Controller(ctx.plant.vehicle(), params, ctx.reference, ctx.period) {}

  /// Memory at the first sample: zero integrals, derivative filters at rest at x0's v and ω.
  State initial_state(const model::StateVector& x0, double t0) const;

  /// One sample at t: fills the held command and the diagnostics and updates `state`. Always true
  /// (PX4 guards a vanishing thrust vector instead of aborting).
  bool update(double t, const model::StateVector& x, State& state, ControlOutput& out, Diagnostics& diag) const;

  /// Steps 1–6 without the actuator: the terms of the sample at (t, x); updates the loop memories.
  void compute(double t, const model::StateVector& x, State& state, Px4Terms& terms) const;

  const Px4Params& params() const { return params_; }
  const Reference& reference() const { return reference_; }
  double period() const { return T_; }

 private:
  /// compute() with the attitude already normalised (update() reuses it for the diagnostics); terms.attitude
  /// is filled only if `attitude_terms` (update() does not read it).
  void compute(double t, const model::StateVector& x, const math::Quat& q_WB, State& state, Px4Terms& terms,
               bool attitude_terms) const;

  model::VehicleParams vehicle_;
  model::Mixer mixer_;
  Px4Params params_;
  Reference reference_;
  double T_;
  px4::PositionControl position_;
  px4::AttitudeControl attitude_;
  px4::RateControl rate_;
};

}  // namespace quadsim::control
