// The geometric tracking controller of Lee, Leok & McClamroch, "Geometric tracking control of a quadrotor
// UAV on SE(3)", CDC 2010 (extended version: arXiv:1003.2005). Equation numbers are the CDC paper's; the
// arXiv v4 numbers, where they differ, in brackets.
//
// The law (CDC (11)–(16) [arXiv (17)–(23), (38)]), written in quadsim's frames (W: z up, gravity −g e_z;
// thrust +f along the body z axis; R = R(q_WB) maps body to inertial):
//
//   e_x = x − x_d,  e_v = v − v_d                                                    (CDC (11),(12))
//   A   = −k_x e_x − k_v e_v + m g e_z + m ẍ_d        (the force the thrust should deliver)  [N]
//   b3_d = A/‖A‖,  f = A · R e_z                                                      (CDC (13),(15))
//   b1c = (cos ψ_d, sin ψ_d, 0),  b2_d = b3_d × b1c / ‖b3_d × b1c‖,  b1_d = b2_d × b3_d
//   R_d = [b1_d b2_d b3_d],  Ω̂_d = R_dᵀ Ṙ_d                                           (CDC (14), [arXiv (38)])
//   Ψ   = ½ tr(I − R_dᵀR),  e_R = ½ (R_dᵀR − RᵀR_d)^∨,  e_Ω = Ω − RᵀR_d Ω_d            (CDC (6),(8),(9))
//   M   = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d)                     (CDC (16))
//
// From Lee's frames to quadsim's (why the signs above are what they are). Lee's inertial and body frames
// have e3 pointing down: m ẍ = m g e3 − f R e3, with f along −b3. Let F = diag(1, −1, −1), the half turn
// about x (F = Fᵀ = F⁻¹, det F = +1). Then x_L = F x_W, R_L = F R F, Ω_L = F Ω_B, M_L = F M_B, J_L = F J F = J
// (J diagonal) turn Lee's model exactly into quadsim's: F ẍ_W = g e3 − (f/m) F R F e3 and F e3 = −e3 give
// ẍ_W = −g e_z + (f/m) R e_z, which is plant.hpp's (7). Mapping the law through F:
//   * A_L = −k_x e_xL − k_v e_vL − m g e3 + m ẍ_dL = F(−k_x e_x − k_v e_v + m g e_z + m ẍ_d) = F A.
//   * Lee's b3_dL = −A_L/‖A_L‖ is R_dL e3 = F R_d F e3 = −F R_d e_z = −F b3_d, so b3_d = +A/‖A‖.
//   * f = −A_L · R_L e3 = −(F A)·(−F R e_z) = A · R e_z.
//   * R_dLᵀR_L = F R_dᵀR F and (F S F)^∨ = F S^∨ for a rotation F: e_RL = F e_R, e_ΩL = F e_Ω, Ψ_L = Ψ;
//     every term of M is covariant the same way, so M keeps Lee's form and signs verbatim.
//   * Lee's b2_dL = b3_dL × b1_dL/‖·‖ with b1_dL = F b1c becomes b2_d = b3_d × b1c/‖·‖ (F preserves ×), and
//     b1_dL = b2_dL × b3_dL becomes b1_d = b2_d × b3_d: the construction is unchanged.
//   Check: a small tilt R = R_d exp(θ â) gives R_dᵀR ≈ I + θâ, e_R ≈ θ a, M ≈ −k_R θ a (restoring).
//
// Ω_d and Ω̇_d: the ANALYTIC route (not a backward difference of R_d). Why: the reference supplies x_d up
// to snap and ψ_d to ψ̈_d exactly (reference.hpp), so R_d's two derivatives are available in closed form;
// the law is then a true continuous function of (t, x) (law() below can be evaluated inside an ODE
// right-hand side and checked against finite differences), it has no half-sample lag and no k = 0 special
// case, and State carries no derivative memory. The derivatives need ė_v and ë_v, which contain the
// measured acceleration; as Lee's model has no other force, we use the plant model with the commanded
// thrust of this evaluation: ė_v = (f/m) R e_z − g e_z − ẍ_d, ë_v = (ḟ/m) R e_z + (f/m) R(Ω × e_z) − x_d⁽³⁾,
// ḟ = Ȧ · R e_z + A · R(Ω × e_z). This is exact for the ideal actuator in continuous time; under the
// zero-order hold it is exact at the sample instant (f is the value held next); under saturation it uses
// the unsaturated f. Then Ȧ = −k_x e_v − k_v ė_v + m x_d⁽³⁾, Ä = −k_x ė_v − k_v ë_v + m x_d⁽⁴⁾, the derivatives
// of the normalised vectors b3_d, b2_d follow from d/dt(u/‖u‖), and
// Ω_d = (R_dᵀṘ_d)^∨, Ω̇_d = (R_dᵀR̈_d)^∨ (Ṙ_dᵀṘ_d is symmetric and drops out), both in the desired frame D.
//
// Gyroscopic rotor torque: quadsim's plant has G_a = Ω × (h_r e_z) (plant.hpp (10)). Lee's model has no
// rotor momentum and the law does not compensate it; with I_r > 0 the closed loop sees it as a disturbance
// (the paper's default study vehicle has I_r = 0).
//
// The object holds parameters only (VehicleParams and the Mixer by value: no pointer into a plant, safe to
// copy and share between threads) and is immutable; update() is const and allocates nothing.
#pragma once

#include <Eigen/Dense>

#include "quadsim/control/actuation.hpp"
#include "quadsim/control/controller.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/math/quaternion.hpp"
#include "quadsim/model/state.hpp"
#include "quadsim/model/vehicle.hpp"

namespace quadsim::control {

/// The vehicle and gains of Lee et al.'s numerical example (CDC §V [arXiv §VII]).
struct LeePaperExample {
  static constexpr double mass = 4.34;                                 ///< m [kg]
  static constexpr double inertia_x = 0.0820;                          ///< J_11 [kg m²]
  static constexpr double inertia_y = 0.0845;                          ///< J_22 [kg m²]
  static constexpr double inertia_z = 0.1377;                          ///< J_33 [kg m²]
  static constexpr double k_x_per_mass = 16.0;                         ///< k_x = 16 m [N/m per kg = 1/s²]
  static constexpr double k_v_per_mass = 5.6;                          ///< k_v = 5.6 m [N s/m per kg = 1/s]
  static constexpr double k_R = 8.81;                                  ///< [N m]
  static constexpr double k_Omega = 2.54;                              ///< [N m s/rad]
  static Eigen::Vector3d inertia() { return {inertia_x, inertia_y, inertia_z}; }
};

/// Gains of the law (CDC (13)–(16)); scalars, as in the paper. SI units.
struct LeeParams {
  double k_x = 0.0;      ///< position gain [N/m]
  double k_v = 0.0;      ///< velocity gain [N s/m]
  double k_R = 0.0;      ///< attitude gain [N m] (e_R is dimensionless: sin of the error angle)
  double k_Omega = 0.0;  ///< angular-rate gain [N m s/rad]
  Actuator actuator = Actuator::Ideal;  ///< how the commanded wrench reaches the plant (actuation.hpp)

  /// The paper's gains carried over to `v`, keeping the paper's closed-loop natural frequencies and damping.
  /// Translation: m ë + k_v ė + k_x e = 0 has ω_n = sqrt(k_x/m) = 4 rad/s and ζ = k_v/(2 sqrt(k_x m)) = 0.7
  /// for any m if k_x = 16 m, k_v = 5.6 m (the paper's own form), so k_x, k_v scale with the mass ratio.
  /// Attitude, per axis: J_i ë + k_Ω ė + k_R e = 0 keeps ω_n,i = sqrt(k_R/J_i) and ζ_i = k_Ω/(2 sqrt(k_R J_i))
  /// iff k_R and k_Ω both scale by J_i,v/J_i,paper. The law has scalar gains, so one ratio serves all three
  /// axes: the mean r̄ of the three diagonal ratios (exact when the inertia scales uniformly; otherwise
  /// axis i's ω_n and ζ are off by the factor sqrt(r̄/r_i)). k_R = 8.81 r̄, k_Ω = 2.54 r̄.
  static LeeParams scaled_from_paper(const model::VehicleParams& v);
};

/// Every intermediate of one evaluation of the law at (t, x). Inertial (W) unless marked _B (body) or _D
/// (the desired frame R_d). SI units.
struct LeeTerms {
  DesiredSignals desired;                                      ///< x_d .. x_d⁽⁴⁾, ψ_d, ψ̇_d, ψ̈_d
  ControllerFailure failure = ControllerFailure::None;         ///< why law() returned false
  double failure_value = 0.0, failure_floor = 0.0;             ///< the quantity below its floor, and the floor
  math::Quat q_WB = math::Quat::Identity();                    ///< measured attitude, normalised
  Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();          ///< R = R(q_WB)
  Eigen::Vector3d e_x_W = Eigen::Vector3d::Zero();             ///< e_x = x − x_d [m]
  Eigen::Vector3d e_v_W = Eigen::Vector3d::Zero();             ///< e_v = v − v_d [m/s]
  Eigen::Vector3d A_W = Eigen::Vector3d::Zero();               ///< A, the desired thrust force [N]
  double A_norm = 0.0;                                         ///< ‖A‖ [N]
  Eigen::Vector3d A_dot_W = Eigen::Vector3d::Zero();           ///< Ȧ [N/s]
  Eigen::Vector3d A_ddot_W = Eigen::Vector3d::Zero();          ///< Ä [N/s²]
  Eigen::Vector3d b1c_W = Eigen::Vector3d::UnitX();            ///< heading direction (cos ψ_d, sin ψ_d, 0)
  Eigen::Vector3d b3_d_W = Eigen::Vector3d::UnitZ();           ///< desired thrust direction A/‖A‖
  Eigen::Vector3d b3_d_dot_W = Eigen::Vector3d::Zero();        ///< ḃ3_d [1/s]
  Eigen::Vector3d b3_d_ddot_W = Eigen::Vector3d::Zero();       ///< b̈3_d [1/s²]
  Eigen::Matrix3d R_d = Eigen::Matrix3d::Identity();           ///< R_d = [b1_d b2_d b3_d] (D → W)
  Eigen::Matrix3d R_d_dot = Eigen::Matrix3d::Zero();           ///< Ṙ_d [1/s]
  Eigen::Matrix3d R_d_ddot = Eigen::Matrix3d::Zero();          ///< R̈_d [1/s²]
  Eigen::Vector3d Omega_d_D = Eigen::Vector3d::Zero();         ///< Ω_d = (R_dᵀṘ_d)^∨ [rad/s]
  Eigen::Vector3d Omega_d_dot_D = Eigen::Vector3d::Zero();     ///< Ω̇_d [rad/s²]
  double Psi = 0.0;                                            ///< Ψ = ½ tr(I − R_dᵀR) ∈ [0, 2]
  Eigen::Vector3d e_R_B = Eigen::Vector3d::Zero();             ///< e_R (dimensionless, ‖e_R‖ = sin angle)
  Eigen::Vector3d e_Omega_B = Eigen::Vector3d::Zero();         ///< e_Ω = Ω − RᵀR_d Ω_d [rad/s]
  double f = 0.0;                                              ///< commanded thrust f = A · R e_z [N]
  Eigen::Vector3d M_B = Eigen::Vector3d::Zero();               ///< commanded body torque [N m]
};

/// Ψ(R, R_d) = ½ tr(I − R_dᵀR) (CDC (6)); for a rotation R_dᵀR by θ about any axis, Ψ = 1 − cos θ.
double attitude_error_function(const Eigen::Matrix3d& R_d, const Eigen::Matrix3d& R);

/// e_R = ½ (R_dᵀR − RᵀR_d)^∨ (CDC (8)), in body axes; = sin θ a for R_dᵀR = exp(θ â).
Eigen::Vector3d attitude_error_vector(const Eigen::Matrix3d& R_d, const Eigen::Matrix3d& R);

/// Lee, Leok & McClamroch's geometric tracking controller on SE(3) (CDC 2010, (11)–(16)): parameters only,
/// immutable; per-flight memory in State. update() once per sample gives f [N] and M [N m] from e_x, e_v,
/// e_R, e_Ω.
class LeeController {
 public:
  using Params = LeeParams;             ///< section `controller` with type "lee"
  using DiagnosticsType = Diagnostics;  ///< the generic diagnostics only

  /// Per-flight memory. The analytic Ω_d needs none; only the sample counter.
  struct State {
    long k = 0;  ///< samples taken
  };

  /// `period` T = 1/rate [s] of the sampled loop (kept for the integrator; the law itself is continuous).
  /// Throws std::invalid_argument if a gain is negative or not finite, T ≤ 0, or the vehicle has m ≤ 0 or
  /// a non-positive inertia (the stability conditions are verify/lee_conditions.hpp's business).
  LeeController(const model::VehicleParams& vehicle, const LeeParams& params, Reference reference, double period);
  /// The same from a flight's context (control/controller.hpp); the DT blend is Kang's and not used.
  LeeController(const ControllerContext& ctx, const LeeParams& params)
      : LeeController(ctx.plant.vehicle(), params, ctx.reference, ctx.period) {}

  /// Memory at the first sample (nothing depends on x0: the law has no integrator and no shaping).
  State initial_state(const model::StateVector& x0, double t0) const;

  /// One sample at t: computes the held command and the generic diagnostics, increments k. Returns false
  /// and leaves `state` and `out` unchanged when ‖A‖/m < 1e-9 m/s² (b3_d undefined) or ‖b3_d × b1c‖ < 1e-9
  /// (the heading direction is parallel to the thrust direction: b2_d undefined); `diag` then still
  /// carries the desired signals and u_d. Only the generic diagnostics are filled (attitude_error is
  /// R_dᵀR as a rotation, rate_error ‖e_Ω‖); Lee's conditions are judged per start (verify/lee_conditions).
  bool update(double t, const model::StateVector& x, State& state, ControlOutput& out, Diagnostics& diag) const;

  /// The continuous-time law at (t, x): fills every term. Same failure cases as update(); the terms
  /// computed before the failure (desired signals, A) are set. `state` is unused (analytic Ω_d).
  bool law(double t, const model::StateVector& x, const State& state, LeeTerms& out) const;

  const LeeParams& params() const { return params_; }
  const model::VehicleParams& vehicle() const { return vehicle_; }
  const model::Mixer& mixer() const { return mixer_; }
  const Reference& reference() const { return reference_; }
  double period() const { return T_; }

 private:
  model::VehicleParams vehicle_;
  model::Mixer mixer_;
  LeeParams params_;
  Reference reference_;
  double T_;
};

}  // namespace quadsim::control
