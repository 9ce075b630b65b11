// The initial-state space of a Monte-Carlo study as the unit box [0, 1]^dim, for `quadsim falsify`.
//
// SearchSpace::at(u) maps a point of the box to an initial condition. The map is built so that the
// push-forward of the uniform distribution on [0, 1]^dim is exactly the study's distribution, the one
// sample_initial_condition draws from (sampler.hpp). A box-constrained optimiser then searches the very
// space the study samples, and uniform points of the box are a Monte-Carlo study of it.
//
// Coordinates, in this order (a quantity the study does not randomise takes none):
//   attitude   UniformSO3: 3 (Shoemake's u1, u2, u3); TiltLimited: 3 (u1 cap area, u2 azimuth, u3
//              heading); Fixed: 0.
//   position   one per axis with position_min < position_max (x, y, z order); a fixed axis takes none.
//   velocity   3 if velocity_radius > 0: radius, polar direction, azimuth; 0 otherwise.
//   body rate  3 if body_rate_radius > 0, as the velocity.
// The default study (default_study_sampler) has dim = 3 + 3 + 3 + 3 = 12.
//
// Why the push-forward is the study's distribution (measure preservation):
//  - The sampler draws attitude, position, velocity and body rate from independent RunRng streams,
//    so the study's distribution is the product of the four marginals; at() uses disjoint coordinates
//    for the four quantities, so the uniform distribution on the box pushes forward to a product too,
//    and it suffices that each block pushes U[0,1]^k forward to the sampler's marginal.
//  - Attitude and position: at() applies the sampler's own formula (sampler.hpp) to its coordinates.
//    The sampler's uniforms are on [0, 1) and the box is closed; the two differ by a null set. (The
//    TiltLimited u1 is kept below 1 so that a cap of 180° never reaches the singular n = −e_z of p_min;
//    a null set again.)
//  - Balls: the sampler takes p ~ U[−1,1)³ rejected until ‖p‖ ≤ 1, i.e. U on the unit ball (a uniform
//    distribution conditioned on a subset is uniform on it), scaled by R. In spherical coordinates the
//    uniform ball has density 3 r² dr / R³ · d(cos θ)/2 · dφ/(2π), a product: r has CDF (r/R)³ (inverse:
//    r = R u^(1/3)), cos θ is U[−1, 1] (z = 1 − 2u) and φ is U[0, 2π) (φ = 2πu), independently. So
//    (R u_r^(1/3)) · (√(1 − z²) cos φ, √(1 − z²) sin φ, z) is uniform on the ball of radius R.
// tests/montecarlo/test_search_space.cpp checks every block with two-sample KS tests against
// sample_initial_condition, with a deliberately wrong map (radius R·u) as the negative control.
//
// The map is a pure function of (params, u); it does not allocate.
#pragma once

#include <string>
#include <vector>

#include "quadsim/montecarlo/sampler.hpp"

namespace quadsim::montecarlo {

/// The unit box [0, 1]^dim() whose uniform push-forward under at() is the study's distribution of
/// initial conditions (see the file comment for the coordinates and the argument).
class SearchSpace {
 public:
  /// Throws std::invalid_argument with validate()'s message if `params` are invalid.
  explicit SearchSpace(const SamplerParams& params);

  /// Number of coordinates (0 when nothing is random).
  int dim() const { return dim_; }

  /// The initial condition of point u ∈ [0, 1]^dim (dim() doubles; may be null when dim() == 0).
  /// Coordinates outside [0, 1] are clamped into it; a NaN coordinate throws std::invalid_argument.
  /// Units as InitialCondition: m, m/s, rad/s; the quaternion is unit with w ≥ 0.
  InitialCondition at(const double* u) const;

  /// One name per coordinate, e.g. "attitude_u1", "position_x_u", "velocity_radius_u" (the _u suffix:
  /// a coordinate in [0, 1], not a physical value).
  std::vector<std::string> coordinate_names() const;

  const SamplerParams& params() const { return params_; }

 private:
  SamplerParams params_;
  int dim_ = 0;
  int attitude_dims_ = 0;
  int position_axes_[3] = {-1, -1, -1};  ///< coordinate index of each axis, −1 if fixed
  int velocity_at_ = -1, body_rate_at_ = -1;  ///< first coordinate of each ball, −1 if none
};

}  // namespace quadsim::montecarlo
