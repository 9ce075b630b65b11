// Reference generators — SPEC.md §3 (what the reference supplies) and §8 (the generators).
//
// A reference supplies x_r and its derivatives up to snap, in inertial coordinates (W, z up), and the
// heading ψ_r with two derivatives. Every derivative is analytic (SPEC D12: the controller needs
// x_r⁽³⁾, x_r⁽⁴⁾ exactly). Velocity references are integrated to positions in closed form.
// SI units throughout: m, s, rad.
#pragma once

#include <Eigen/Dense>
#include <variant>
#include <vector>

namespace quadsim::control {

/// Desired (or reference) signals at one instant: position [m] with derivatives up to snap, in W,
/// and the heading ψ [rad] (twist about inertial z, SPEC §0) with two derivatives.
struct DesiredSignals {
  Eigen::Vector3d x = Eigen::Vector3d::Zero();  ///< x [m]
  Eigen::Vector3d v = Eigen::Vector3d::Zero();  ///< ẋ [m/s]
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  ///< ẍ [m/s²]
  Eigen::Vector3d j = Eigen::Vector3d::Zero();  ///< x⁽³⁾ [m/s³]
  Eigen::Vector3d s = Eigen::Vector3d::Zero();  ///< x⁽⁴⁾ [m/s⁴]
  double psi = 0.0;                             ///< ψ [rad] (not wrapped: continuous in t)
  double psi_dot = 0.0;                         ///< ψ̇ [rad/s]
  double psi_ddot = 0.0;                        ///< ψ̈ [rad/s²]
};

// --- Position generators (SPEC §8). Each evaluate() fills x..s and leaves the ψ fields zero. ----------
// validate() throws std::invalid_argument naming the bad parameter; Reference's constructor calls it.

/// Constant position; all derivatives zero.
struct HoverReference {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< x_r [m]

  void validate() const;
  DesiredSignals evaluate(double t) const noexcept;
};

/// Piecewise-constant velocity levels v_0, v_1, … [m/s]; v_i is reached after switch_times[i−1] [s].
/// T_r = rise_time = 0: raw steps, x_r = x0 + v_0 t + Σ Δv_i (t − t_i)₊, v_r steps, a_r = j_r = s_r = 0
/// (the Dirac of a raw step is ignored, SPEC §8). T_r > 0: each step Δv_i = v_i − v_{i−1} is blended in
/// over [t_i, t_i + T_r] by the septic smoothstep S(τ) = 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷, τ = (t − t_i)/T_r,
/// whose derivatives up to S''' vanish at τ = 0 and 1, so x_r is C⁴ (snap continuous).
/// If switch times are closer than T_r the rises overlap and simply superpose.
/// Preconditions (validate): levels non-empty, switch_times.size() == levels.size() − 1, switch times
/// strictly increasing, rise_time ≥ 0, all finite.
struct VelocityStepsReference {
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();  ///< x_r(0) [m]
  std::vector<Eigen::Vector3d> levels;           ///< v_0, v_1, … [m/s]
  std::vector<double> switch_times;              ///< t_1 < t_2 < … [s]
  double rise_time = 0.0;                        ///< T_r [s]

  void validate() const;
  DesiredSignals evaluate(double t) const noexcept;
};

/// v_r = A sin(2πf t + φ), x_r = x0 + A/(2πf) (cos φ − cos(2πf t + φ))  (so x_r(0) = x0).
/// Preconditions: frequency_hz > 0, all finite.
struct SineVelocityReference {
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();         ///< x_r(0) [m]
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  ///< A [m/s]
  double frequency_hz = 1.0;                            ///< f [Hz]
  double phase_rad = 0.0;                               ///< φ [rad]

  void validate() const;
  DesiredSignals evaluate(double t) const noexcept;
};

/// Horizontal circle through x0: x_r = x0 + r [cos ωt − 1, sin ωt, 0] (centre x0 − r e_x,
/// counter-clockwise seen from above for ω > 0). Preconditions: radius ≥ 0, all finite.
struct CircleReference {
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();  ///< x_r(0) [m]
  double radius = 1.0;                           ///< r [m]
  double angular_rate = 1.0;                     ///< ω [rad/s]

  void validate() const;
  DesiredSignals evaluate(double t) const noexcept;
};

/// Heading ψ_r = ψ0 + rate t, ψ̇_r = rate, ψ̈_r = 0 (SPEC §8). Preconditions: finite.
struct HeadingReference {
  double psi0 = 0.0;  ///< ψ_r(0) [rad]
  double rate = 0.0;  ///< ψ̇_r [rad/s]

  void validate() const;
};

using PositionReference =
    std::variant<HoverReference, VelocityStepsReference, SineVelocityReference, CircleReference>;

/// A complete reference: one position generator plus the heading. Immutable, validated on construction.
class Reference {
 public:
  /// Throws std::invalid_argument if a generator's parameters are invalid.
  explicit Reference(PositionReference position, HeadingReference heading = {});

  /// x_r⁽ᵏ⁾(t), k = 0..4, and ψ_r, ψ̇_r, ψ̈_r at time t [s]. No allocation.
  DesiredSignals evaluate(double t) const noexcept;

  const PositionReference& position() const noexcept { return position_; }
  const HeadingReference& heading() const noexcept { return heading_; }

 private:
  PositionReference position_;
  HeadingReference heading_;
};

}  // namespace quadsim::control
