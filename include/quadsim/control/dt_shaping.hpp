// DT trajectory shaping — SPEC.md §3, departure D13.
//
// The desired trajectory is the reference plus a decaying blend that makes the closed loop start with
// zero error: x_d⁽ᵏ⁾ = x_r⁽ᵏ⁾ + δ⁽ᵏ⁾ (k = 0..4), ψ_d⁽ᵏ⁾ = ψ_r⁽ᵏ⁾ + δ_ψ⁽ᵏ⁾ (k = 0..2), with
//   δ(t) = P(t) e^{−a t},  P(t) = c0 + c1 t + c2 t² + c3 t³,   δ⁽ᵏ⁾(0) = D_k (k = 0..3),
//   c0 = D0, c1 = D1 + a c0, c2 = (D2 + 2a c1 − a² c0)/2, c3 = (D3 + 6a c2 − 3a² c1 + a³ c0)/6,
//   δ⁽ᵏ⁾(t) = e^{−a t} Σ_{j=0}^{min(k,3)} C(k,j) P⁽ʲ⁾(t) (−a)^{k−j}   (Leibniz).
// Position: D0 = x0 − x_r(0), D1 = v0 − v_r(0), D2 = s0 b3₀ − g e_z − a_r(0), D3 = j* − j_r(0),
//   b3₀ = R0 e_z, j* = 0 or (rate-matched) s0 R0 (ω0 × e_z).
// Yaw: D0 = wrap(heading(q0) − ψ_r(0)), D1 = ψ̇* − ψ̇_r(0), D2 = −ψ̈_r(0), D3 = 0;
//   ψ̇* = 0, or (rate-matched) n0·Ω0 (mode T) resp. n0·Ω0 + h0/(1 + n0_z) (mode E),
//   n0 = b3₀, Ω0 = R0 ω0, ṅ0 = Ω0 × n0, h0 = e_z·(n0 × ṅ0).
// Result (with e = 0 ⇒ ũ = 0): e(0) = 0, u_d(0) = s0 b3₀, q̃(0) = ±1, u̇_d(0) = j*, ω_d(0) = 0 or ω0.
#pragma once

#include <Eigen/Dense>

#include "quadsim/control/reference.hpp"
#include "quadsim/math/quaternion.hpp"

namespace quadsim::control {

/// Parameters of the DT shaping of the reference (config `reference.dt_shaping`; the blend is defined below).
struct DtShapingParams {
  bool enabled = true;        ///< false: apply() returns the reference unchanged
  double a = 2.0;             ///< blend decay rate a > 0 [1/s]
  double s0 = 0.0;            ///< initial thrust acceleration ‖u_d(0)‖ [m/s²] (> 0); 0 means: use g
  bool rate_matched = false;  ///< true: j* and ψ̇* match the initial body rate (ω̃(0) = 0, V(0) = 0)
};

/// The blend δ, δ_ψ of one flight. Immutable; built once from the initial state.
class DtShaping {
 public:
  /// A disabled blend (apply() is the identity).
  DtShaping() = default;

  /// Preconditions: params.a > 0 and finite, params.s0 ≥ 0, gravity > 0, q0_WB unit (either sign;
  /// q and −q give the same blend since heading is wrapped). explicit_attitude_mode selects mode E's ψ̇*
  /// (SPEC §4 step 6); it matters only when rate_matched. Mode E's ψ̇* has the term h0/(1 + n0_z),
  /// singular for an exactly inverted start (n0_z = −1): it is computed as is (inf/NaN there, huge
  /// near it) — mode E is unusable near inversion anyway. Throws std::invalid_argument on bad params.
  /// reference_at_0 = reference.evaluate(0); x0_W [m], v0_W [m/s], w0_B body rate [rad/s], gravity [m/s²].
  static DtShaping build(const DtShapingParams& params, const DesiredSignals& reference_at_0,
                         const Eigen::Vector3d& x0_W, const Eigen::Vector3d& v0_W,
                         const math::Quat& q0_WB, const Eigen::Vector3d& w0_B, double gravity,
                         bool explicit_attitude_mode);

  /// x_d⁽ᵏ⁾ = x_r⁽ᵏ⁾ + δ⁽ᵏ⁾, ψ_d⁽ᵏ⁾ = ψ_r⁽ᵏ⁾ + δ_ψ⁽ᵏ⁾ at t ≥ 0 [s]; identity when disabled. No allocation.
  DesiredSignals apply(const DesiredSignals& reference_at_t, double t) const noexcept;

  /// The blend alone: δ⁽ᵏ⁾ in x..s, δ_ψ⁽ᵏ⁾ in psi..psi_ddot (all zero when disabled).
  DesiredSignals blend(double t) const noexcept;

  bool enabled() const noexcept { return enabled_; }
  double decay_rate() const noexcept { return a_; }
  /// Polynomial coefficients: row i = component (x, y, z, ψ), column k = c_k.
  const Eigen::Matrix4d& coefficients() const noexcept { return c_; }

 private:
  bool enabled_ = false;
  double a_ = 0.0;
  Eigen::Matrix4d c_ = Eigen::Matrix4d::Zero();
  /// δ⁽ᵏ⁾(t) e^{a t} as a cubic in t, k = 0..4: column p of poly_[k] multiplies t^p. Expanded from the
  /// Leibniz sum at build time so blend() is five Horner evaluations and one exp.
  Eigen::Matrix4d poly_[5] = {Eigen::Matrix4d::Zero(), Eigen::Matrix4d::Zero(), Eigen::Matrix4d::Zero(),
                              Eigen::Matrix4d::Zero(), Eigen::Matrix4d::Zero()};
};

/// Lower bound of ‖u_d(t)‖ = ‖ẍ_d + g e_z‖ along the (ideally tracked) DT path for a start at rest at
/// a hover reference with j* = 0 and tilt θ0 = tilt0 ∈ [0, π] rad (SPEC §3):
///   g s0 sin θ0 / sqrt(s0² + g² − 2 g s0 cos θ0)   [m/s²],
/// the distance from the origin to the line through g e_z and s0 b3₀ on which u_d moves. It is attained
/// when f* = g (g − s0 cos θ0)/(s0² + g² − 2 g s0 cos θ0) ∈ [−3e⁻², 1] (always for s0 = g or θ0 ≥ 90°).
/// Degenerate case θ0 = 0, s0 = g (the path is the single point g e_z): returns g.
double dt_min_thrust_bound(double s0, double g, double tilt0);

}  // namespace quadsim::control
