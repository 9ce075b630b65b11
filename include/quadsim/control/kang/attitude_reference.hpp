// Kang's attitude references — SPEC.md §4 steps 6–8 (modes T and E, D10) and §5 (mode P: paper (31)–(33), D9).
//
// An attitude reference turns the thrust direction n of step 5 and the desired heading into the attitude
// error that the torque law (control/kang/torque_law.hpp) acts on:
//   mode T, transport (default): q_d is a controller state, transported along n, with heading feedback
//           through sin e_ψ [D10]; no singularity, allows flips            → TransportReference
//   mode E, explicit: q_d = p_min(n) ⊗ q_z(ψ_d), algebraic; singular at n = −e_z → explicit_attitude
//   both:   Ω_d, Ω̇_d (step 6), q̃ with the shortest-rotation sign rule (step 7), ω_d, ω̇_d, ω̃ (step 8)
//                                                                          → attitude_error
//   mode P, paper-literal: q̃ = p_min(Rᵀ n)* replaces steps 6–8; q_d = q ⊗ q̃* depends on q, so the yaw row
//           of (17) is ill-posed (SPEC §5; reproduction only)              → paper_attitude_error
// W is inertial (z up), B the body frame; R = R(q) is always the *measured* attitude's (SPEC §9).
// Pure functions and an immutable class: the per-flight memory (q_d⁻, n⁻, s⁻) is the caller's.
//
// The per-sample functions are inline so that KangController::update (flattened) inlines them without LTO
// too. Their expressions keep the operation order of the controller they were taken from (issue 16), so
// flights are bit-identical to it — down to the sign bits of the NaNs mode E produces at n = −e_z, which
// out-of-line calls did not keep (the compiler may rewrite −a + b as b − a: exact, except for a NaN's sign).
#pragma once

#include <Eigen/Dense>

#include "quadsim/math/quaternion.hpp"

namespace quadsim::control::kang {

/// The thrust direction n = u_d/‖u_d‖ in W with its first two time derivatives and the z component of
/// n × ṅ (SPEC step 5), from which every attitude reference is built.
struct ThrustDirection {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();      ///< n, a unit vector [1]
  Eigen::Vector3d n_dot = Eigen::Vector3d::Zero();   ///< ṅ [1/s]
  Eigen::Vector3d n_ddot = Eigen::Vector3d::Zero();  ///< n̈ [1/s²]
  double h = 0.0;      ///< h = n_x ṅ_y − n_y ṅ_x [1/s]
  double h_dot = 0.0;  ///< ḣ = n_x n̈_y − n_y n̈_x [1/s²]
};

/// The desired heading ψ_d (twist about W z, SPEC §0 heading(q); not wrapped) and its derivatives.
struct DesiredHeading {
  double psi = 0.0;       ///< ψ_d [rad]
  double psi_dot = 0.0;   ///< ψ̇_d [rad/s]
  double psi_ddot = 0.0;  ///< ψ̈_d [rad/s²]
};

/// A desired attitude q_d (body → W) with R(q_d) e_z = n, and its twist rate s about n (SPEC step 6).
struct DesiredAttitude {
  math::Quat q_d = math::Quat::Identity();  ///< q_d, unit [1]
  double s = 0.0;                           ///< s [rad/s]
  double s_dot = 0.0;                       ///< ṡ [rad/s²]
};

/// Mode E (SPEC step 6): q_d = p_min(n) ⊗ q_z(ψ_d), s = ψ̇_d − h/(1+n_z),
/// ṡ = ψ̈_d − ḣ/(1+n_z) + h ṅ_z/(1+n_z)². Precondition n_z > −1: at n = −e_z it returns inf/NaN, and it is
/// ill-conditioned near there (h/(1+n_z) ~ |ṅ|/ε).
inline DesiredAttitude explicit_attitude(const ThrustDirection& dir, const DesiredHeading& heading) {
  const Eigen::Vector3d& n = dir.n;
  const double one_nz = 1.0 + n.z();
  DesiredAttitude a;
  a.q_d = math::p_min(n) * math::q_z(heading.psi);
  a.s = heading.psi_dot - dir.h / one_nz;
  a.s_dot = heading.psi_ddot - dir.h_dot / one_nz + dir.h * dir.n_dot.z() / (one_nz * one_nz);
  return a;
}

/// Parameters of mode T. Immutable once given to TransportReference, which validates them.
struct TransportParams {
  double k_psi = 2.0;           ///< heading gain k_ψ [1/s], ≥ 0 (D10)
  double period = 1.0 / 400.0;  ///< sample period T [s], > 0: the transport step
  /// Throws std::invalid_argument naming the first parameter out of range (or not finite).
  void validate() const;
};

/// Which formula TransportReference::initial used.
enum class TransportStart {
  Generic,        ///< 1 + n_z > 1e-12: q_d = p_min(n) ⊗ q_z(ψ_d)
  TurnOntoThrust, ///< n = −e_z, body z not antiparallel to n: q_d = p_between(b3, n) ⊗ q
  HalfTurn        ///< n = −e_z = −b3 as well: q_d = q ⊗ q_x(π)
};

/// q_d at the first sample and the formula that produced it.
struct TransportInitial {
  math::Quat q_d = math::Quat::Identity();  ///< q_d, unit [1]
  TransportStart start = TransportStart::Generic;
};

/// Mode T (SPEC step 6, D10): q_d is carried from sample to sample along n. Holds parameters only.
class TransportReference {
 public:
  /// Throws std::invalid_argument if `params` is out of range.
  explicit TransportReference(const TransportParams& params);

  /// q_d at k = 0 for thrust direction n, heading ψ_d [rad] and measured attitude q_WB: p_min(n) ⊗ q_z(ψ_d)
  /// while 1 + n_z > 1e-12. At n = −e_z p_min is singular: then the measured attitude turned minimally
  /// onto n, p_between(b3, n) ⊗ q (b3 = R(q) e_z), or, when b3 = −n too, the half turn q ⊗ q_x(π) about
  /// body x (any horizontal body axis gives R(q_d) e_z = −b3 = n; q_d = q would leave q̃ = 1, no torque).
  /// The last two keep the vehicle's heading, not ψ_d.
  TransportInitial initial(const Eigen::Vector3d& n, double psi_d, const math::Quat& q_WB) const {
    TransportInitial out;
    if (1.0 + n.z() > 1e-12) {
      out.q_d = math::p_min(n) * math::q_z(psi_d);
      out.start = TransportStart::Generic;
      return out;
    }
    const Eigen::Vector3d b3 = math::body_z(q_WB);  // = R(q) e_z (the same expressions as math::rotation's)
    if (b3.dot(n) > -1.0 + 1e-12) {
      out.q_d = math::p_between(b3, n) * q_WB;
      out.start = TransportStart::TurnOntoThrust;
    } else {
      out.q_d = q_WB * math::q_axis(Eigen::Vector3d::UnitX(), math::kPi);
      out.start = TransportStart::HalfTurn;
    }
    return out;
  }

  /// q_d at k ≥ 1: normalize(q_axis(n, T s⁻) ⊗ p_between(n⁻, n) ⊗ q_d⁻), with the current n, the previous
  /// sample's n⁻, s⁻ [rad/s] and q_d⁻ (as stored, before the sign rule). Precondition n⁻·n > −1.
  math::Quat transport(const Eigen::Vector3d& n, const Eigen::Vector3d& n_prev, double s_prev,
                       const math::Quat& q_d_prev) const {
    return math::normalized(math::q_axis(n, p_.period * s_prev) * math::p_between(n_prev, n) * q_d_prev);
  }

  /// The twist rate of a given q_d, with e_ψ = ψ_d − heading(q_d) (entering through its sine and cosine
  /// only, so no wrap is needed) and w_ψ = (1 + n_z)/2:
  ///   s = ψ̇_d + k_ψ w_ψ sin e_ψ,   ṡ = ψ̈_d + k_ψ (½ ṅ_z sin e_ψ + cos e_ψ (w_ψ (ψ̇_d − s) − ½ h)).
  /// (sin e_ψ, not e_ψ: e_ψ itself makes s jump by 2π k_ψ w_ψ where it wraps, near inversion.)
  /// Returns q_d with s and ṡ.
  DesiredAttitude twist(const math::Quat& q_d, const ThrustDirection& dir, const DesiredHeading& heading) const {
    DesiredAttitude a;
    a.q_d = q_d;
    double sin_e, cos_e;
    math::heading_error_sin_cos(q_d, heading.psi, sin_e, cos_e);
    const double w_psi = 0.5 * (1.0 + dir.n.z());
    const double k = p_.k_psi;
    a.s = heading.psi_dot + k * w_psi * sin_e;
    a.s_dot = heading.psi_ddot +
              k * (0.5 * dir.n_dot.z() * sin_e + cos_e * (w_psi * (heading.psi_dot - a.s) - 0.5 * dir.h));
    return a;
  }

  const TransportParams& params() const { return p_; }

 private:
  TransportParams p_;
};

/// Steps 6–8 of modes T and E: the attitude and rate errors of the measured attitude against q_d.
struct AttitudeError {
  Eigen::Vector3d Omega_d_W = Eigen::Vector3d::Zero();      ///< Ω_d = n × ṅ + s n (W) [rad/s]
  Eigen::Vector3d Omega_d_dot_W = Eigen::Vector3d::Zero();  ///< Ω̇_d = n × n̈ + ṡ n + s ṅ (W) [rad/s²]
  math::Quat q_tilde = math::Quat::Identity();  ///< q̃ = ±q_d* ⊗ q (12), the sign making q̃0 ≥ 0 [1]
  bool flipped = false;                         ///< q_d* ⊗ q had q̃0 < 0 and was negated
  Eigen::Vector3d w_d_B = Eigen::Vector3d::Zero();      ///< ω_d = Rᵀ Ω_d (13) [rad/s]
  Eigen::Vector3d w_d_dot_B = Eigen::Vector3d::Zero();  ///< ω̇_d = Rᵀ Ω̇_d − ω × ω_d (13) [rad/s²]
  Eigen::Vector3d w_tilde_B = Eigen::Vector3d::Zero();  ///< ω̃ = ω − ω_d [rad/s]
};

/// Steps 6 (Ω_d, Ω̇_d: the exact angular velocity of q_d and its derivative), 7 and 8 for desired attitude
/// `desired` along `dir`, measured attitude q_WB (unit), R_WB = R(q_WB) and body rate w_B [rad/s].
inline AttitudeError attitude_error(const DesiredAttitude& desired, const ThrustDirection& dir, const math::Quat& q_WB,
                                    const Eigen::Matrix3d& R_WB, const Eigen::Vector3d& w_B) {
  AttitudeError e;
  const Eigen::Vector3d& n = dir.n;
  const Eigen::Matrix3d& R = R_WB;
  e.Omega_d_W = n.cross(dir.n_dot) + desired.s * n;
  e.Omega_d_dot_W = n.cross(dir.n_ddot) + desired.s_dot * n + desired.s * dir.n_dot;
  // Step 7: shortest rotation, keep q̃0 ≥ 0.
  e.q_tilde = desired.q_d.conjugate() * q_WB;
  e.flipped = e.q_tilde.w() < 0.0;
  if (e.flipped) e.q_tilde.coeffs() = -e.q_tilde.coeffs();
  // Step 8, from Ṙ = R [ω]×.
  e.w_d_B = R.transpose() * e.Omega_d_W;
  e.w_d_dot_B = R.transpose() * e.Omega_d_dot_W - w_B.cross(e.w_d_B);
  e.w_tilde_B = w_B - e.w_d_B;
  return e;
}

/// Mode P (SPEC §5): the paper-literal reduced attitude error, body axes.
struct PaperAttitudeError {
  Eigen::Vector3d u_hat_B = Eigen::Vector3d::UnitZ();    ///< û = Rᵀ n (31) [1]
  Eigen::Vector3d u_hat_dot_B = Eigen::Vector3d::Zero(); ///< û̇ = Rᵀ ṅ − ω × û ((33) corrected, D11) [1/s]
  math::Quat q_tilde = math::Quat::Identity();  ///< q̃ = p_min(û)*, the conjugate of (32) [D9]: q̃0 ≥ 0, q̃3 = 0 [1]
  math::Quat q_d = math::Quat::Identity();      ///< q_d = q ⊗ q̃*: it depends on q (no yaw reference) [1]
  Eigen::Vector3d w_tilde_B = Eigen::Vector3d::Zero();  ///< ω̃ = −c + (c_z/(1 + û_z)) û, c = û × û̇ [rad/s]
  Eigen::Vector3d w_d_B = Eigen::Vector3d::Zero();      ///< ω_d = ω − ω̃ [rad/s]
};

/// Mode P for thrust direction n, ṅ (W), measured attitude q_WB, R_WB = R(q_WB) and body rate w_B [rad/s].
/// Precondition û_z > −1 (the body z axis not opposite to n). ω̇_r then comes from the torque law's
/// backward difference (RateDerivative::BackwardDifference).
inline PaperAttitudeError paper_attitude_error(const Eigen::Vector3d& n, const Eigen::Vector3d& n_dot,
                                               const math::Quat& q_WB, const Eigen::Matrix3d& R_WB,
                                               const Eigen::Vector3d& w_B) {
  PaperAttitudeError p;
  const Eigen::Matrix3d& R = R_WB;
  p.u_hat_B = R.transpose() * n;                                 // (31)
  p.u_hat_dot_B = R.transpose() * n_dot - w_B.cross(p.u_hat_B);  // (33) corrected
  p.q_tilde = math::p_min(p.u_hat_B).conjugate();                // conjugate of (32) [D9]
  p.q_d = q_WB * p.q_tilde.conjugate();
  const Eigen::Vector3d c = p.u_hat_B.cross(p.u_hat_dot_B);
  p.w_tilde_B = -c + (c.z() / (1.0 + p.u_hat_B.z())) * p.u_hat_B;
  p.w_d_B = w_B - p.w_tilde_B;
  return p;
}

}  // namespace quadsim::control::kang
