// Initial-condition sampler for the Monte-Carlo batch.
//
// sample_initial_condition(params, seed, run_index) is a pure function: the same arguments give
// bit-identical results (up to the libm caveat of rng.hpp for sin/cos/log) regardless of thread,
// order or how many other runs were sampled. Each quantity draws from its own RunRng sub-stream
// (stream ids in kStream*), so e.g. changing velocity_radius leaves the sampled attitudes unchanged.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "quadsim/math/quaternion.hpp"

namespace quadsim::montecarlo {

using math::Quat;
using math::Vector3d;

/// How the sampler draws the initial attitude q_WB.
enum class AttitudeDistribution {
  UniformSO3,   ///< Haar (uniform) on SO(3), Shoemake's method.
  TiltLimited,  ///< body z uniform (by area) on the band min_tilt_deg ≤ tilt ≤ max_tilt_deg, heading uniform.
  Fixed,        ///< always fixed_attitude.
};

/// The distributions of the sampled initial state (the config's `montecarlo` section); units on each field.
struct SamplerParams {
  AttitudeDistribution attitude = AttitudeDistribution::UniformSO3;
  /// TiltLimited only: cap half-angle [deg], in (0, 180]. 180 reproduces the Haar distribution.
  double max_tilt_deg = 180.0;
  /// TiltLimited only: the band's lower edge [deg], in [0, max_tilt_deg]; = max_tilt_deg fixes the tilt.
  double min_tilt_deg = 0.0;
  /// Fixed only: q_WB, must be unit (|‖q‖ − 1| ≤ 1e-9); returned exactly as given.
  Quat fixed_attitude = Quat::Identity();
  /// Position box in W [m], each axis uniform on [min, max]; min == max fixes that axis.
  Vector3d position_min = Vector3d::Zero();
  Vector3d position_max = Vector3d::Zero();
  /// Velocity v_W [m/s], uniform in the solid ball ‖v‖ ≤ velocity_radius (0 = at rest).
  double velocity_radius = 0.0;
  /// > 0: the shell velocity_min_radius ≤ ‖v‖ ≤ velocity_radius instead of the ball (= fixes the speed).
  double velocity_min_radius = 0.0;
  /// Body rate ω_B [rad/s], uniform in the solid ball ‖ω‖ ≤ body_rate_radius (0 = no rotation).
  double body_rate_radius = 0.0;
  /// > 0: the shell body_rate_min_radius ≤ ‖ω‖ ≤ body_rate_radius (= fixes the body rate's norm).
  double body_rate_min_radius = 0.0;
};

/// One sampled initial state: position and velocity in W, body rate in B, attitude q_WB.
struct InitialCondition {
  Vector3d position_W = Vector3d::Zero();   ///< [m]
  Vector3d velocity_W = Vector3d::Zero();   ///< [m/s]
  Vector3d body_rate_B = Vector3d::Zero();  ///< [rad/s]
  Quat attitude_WB = Quat::Identity();      ///< unit; w ≥ 0 for the random distributions
};

/// RunRng stream ids used by the sampler (part of the reproducibility contract).
inline constexpr std::uint64_t kStreamAttitude = 1;
inline constexpr std::uint64_t kStreamPosition = 2;
inline constexpr std::uint64_t kStreamVelocity = 3;
inline constexpr std::uint64_t kStreamBodyRate = 4;

/// nullopt if params are valid, otherwise a message naming the offending field and value
/// (field names are the member names, so callers can map them to config paths).
std::optional<std::string> validate(const SamplerParams& params);

/// One initial condition, a pure function of (params, seed, run_index).
/// Throws std::invalid_argument with validate()'s message if params are invalid.
///
/// Algorithms (draw order within each stream is fixed):
///  - UniformSO3: u1, u2, u3 ~ U[0,1); with a = √(1−u1), b = √u1 (Shoemake 1992):
///      q = (w, x, y, z) = (b cos 2πu3, a sin 2πu2, a cos 2πu2, b sin 2πu3), then normalised and
///      negated if w < 0 (q and −q are the same rotation; w ≥ 0 makes the output canonical).
///  - TiltLimited: c = cos(tilt) = 1 − u1 (1 − cos θmax) (uniform by area on the cap), or with
///      θmin > 0 c = cos θmin − u1 (cos θmin − cos θmax) (uniform by area on the band), azimuth
///      φ = 2πu2, heading ψ = −π + 2πu3; n = (sin t cos φ, sin t sin φ, c);
///      q = p_min(n) · q_z(ψ), so body_z(q) = n and heading(q) = ψ (p_min has no z part); w ≥ 0.
///  - Balls: p ~ U[−1,1)³ drawn x, y, z, rejected until ‖p‖² ≤ 1, scaled by the radius. Only
///      exact IEEE arithmetic, so bit-portable; radius CDF (r/R)³, direction uniform. A shell
///      (min radius r₀ > 0): the same point p, direction p/‖p‖ and radius ∛(r₀³ + ‖p‖³ (R³ − r₀³))
///      (‖p‖³ is uniform on [0, 1), so r³ is uniform on [r₀³, R³]: uniform in the shell's volume).
///  - Position: min + (max − min)·u per axis (x, y, z), clamped into [min, max] against rounding.
InitialCondition sample_initial_condition(const SamplerParams& params, std::uint64_t seed,
                                          std::uint64_t run_index);

}  // namespace quadsim::montecarlo
