// The plant's state vector and named views into it — SPEC.md §2.
//
// Layout (13 doubles, SI units):
//   [0..2]   x_W  inertial position [m]
//   [3..5]   v_W  inertial velocity [m/s]
//   [6..9]   q_WB attitude, body→inertial, scalar first (w, x, y, z)
//   [10..12] w_B  body angular velocity in body axes [rad/s]
// With rotor dynamics on (vehicle.rotor_dynamics) the plant state is extended to 17 doubles:
//   [0..12]  the 13 above, unchanged
//   [13..16] Ω    rotor speeds [rad/s], rotor i at 13 + i − 1 (layout of model/vehicle.hpp)
// Use the views below, never raw indices.
#pragma once

#include <Eigen/Dense>

#include "quadsim/math/quaternion.hpp"

namespace quadsim::model {

inline constexpr int kStateSize = 13;
using StateVector = Eigen::Matrix<double, kStateSize, 1>;

/// Rotor speeds carried by the extended state (rotor lag on).
inline constexpr int kRotorCount = 4;
/// Size of the state with rotor speeds: the rigid body's 13, then the 4 rotor speeds [rad/s].
inline constexpr int kExtendedStateSize = kStateSize + kRotorCount;
using ExtendedStateVector = Eigen::Matrix<double, kExtendedStateSize, 1>;

/// Offsets of the state's parts: x_W [m], v_W [m/s], q_WB (w, x, y, z), ω_B [rad/s]; in the extended
/// state, then the four rotor speeds Ω_i [rad/s].
struct StateIndex {
  static constexpr int kPosition = 0;
  static constexpr int kVelocity = 3;
  static constexpr int kQuaternion = 6;  // w, then x, y, z
  static constexpr int kBodyRate = 10;
  static constexpr int kRotorSpeed = 13;  // extended state only
};

// Views into any 13-vector expression (StateVector, Eigen::Map over a CVODE N_Vector, ...).
template <class S> auto position_W(S&& s) { return s.template segment<3>(StateIndex::kPosition); }
template <class S> auto velocity_W(S&& s) { return s.template segment<3>(StateIndex::kVelocity); }
template <class S> auto body_rate_B(S&& s) { return s.template segment<3>(StateIndex::kBodyRate); }
/// Rotor speeds Ω [rad/s] of an extended (17-element) state.
template <class S> auto rotor_speed(S&& s) { return s.template segment<kRotorCount>(StateIndex::kRotorSpeed); }
/// The rigid-body part (the first 13 elements) of a 13- or 17-element state.
template <class S> auto rigid_body_state(S&& s) { return s.template head<kStateSize>(); }

template <class S> math::Quat attitude_WB(const S& s) {
  constexpr int i = StateIndex::kQuaternion;
  return math::quat(s[i], s[i + 1], s[i + 2], s[i + 3]);
}
template <class S> void set_attitude_WB(S&& s, const math::Quat& q) {
  constexpr int i = StateIndex::kQuaternion;
  s[i] = q.w();
  s[i + 1] = q.x();
  s[i + 2] = q.y();
  s[i + 3] = q.z();
}

/// Rescales the quaternion block to unit norm (done at every controller sample, SPEC §2).
template <class S> void normalize_attitude(S&& s) {
  auto qv = s.template segment<4>(StateIndex::kQuaternion);
  qv *= math::inverse_norm(qv.squaredNorm());  // no sqrt or division when |q| ≈ 1 (math/quaternion.hpp)
}

/// Builds a state from its parts.
inline StateVector make_state(const Eigen::Vector3d& x_W, const Eigen::Vector3d& v_W,
                              const math::Quat& q_WB, const Eigen::Vector3d& w_B) {
  StateVector s;
  position_W(s) = x_W;
  velocity_W(s) = v_W;
  set_attitude_WB(s, q_WB);
  body_rate_B(s) = w_B;
  return s;
}

}  // namespace quadsim::model
