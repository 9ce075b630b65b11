// What a vehicle can do against its rotors and whether its inertia is a rigid body's: the checks
// `config validate`, `certify` and the config parser apply to a vehicle (docs/verdicts_decay_growth.md
// shows what a vehicle that cannot hover does to the verdicts). Pure functions of VehicleParams.
#pragma once

#include <Eigen/Dense>
#include <cmath>

#include "quadsim/model/vehicle.hpp"

namespace quadsim::model {

/// Thrust-to-weight ratio at the top rotor speed of the "+" mixer: 4 b Ω_max² / (m g), dimensionless;
/// 0 when Ω_max is not given (0). Equals (Ω_max / Ω_hover)², Ω_hover = VehicleParams::hover_rotor_speed().
/// Precondition: m, g, b > 0.
inline double thrust_to_weight(const VehicleParams& v) {
  return 4.0 * v.thrust_coefficient * v.max_rotor_speed * v.max_rotor_speed / (v.mass * v.gravity);
}

/// Whether a diagonal inertia I = (I_x, I_y, I_z) [kg m²] (principal moments, all > 0) is one a rigid body
/// can have: the triangle inequalities I_x + I_y ≥ I_z, I_y + I_z ≥ I_x, I_z + I_x ≥ I_y (each moment is a sum
/// of the mass's squared distances to two axes). Equality (a flat body, e.g. I_z = I_x + I_y for a planar
/// frame) is allowed with a relative tolerance of 1e-9 for the decimal round-off of a config.
inline bool inertia_is_rigid_body(const Eigen::Vector3d& I) {
  const double tol = 1e-9 * I.sum();
  return I.x() + I.y() >= I.z() - tol && I.y() + I.z() >= I.x() - tol && I.z() + I.x() >= I.y() - tol;
}

}  // namespace quadsim::model
