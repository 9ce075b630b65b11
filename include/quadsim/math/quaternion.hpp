// Quaternion helpers — SPEC.md §0.
//
// Convention: Hamilton product, scalar first, unit quaternions only. A vehicle attitude q_WB maps
// body-frame (B) coordinates to the inertial frame (W, z up): v_W = R(q_WB) v_B.
//
// We use Eigen::Quaterniond as the storage type because its product is the Hamilton product and its
// toRotationMatrix() is R(q) of SPEC §0. Never construct one from a Vector4d or a raw pointer: Eigen's
// storage order is (x, y, z, w). Construct with Quat(w, x, y, z) or quadsim::math::quat(w, x, y, z),
// and read with w(), x(), y(), z().
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "quadsim/math/elementary.hpp"

namespace quadsim::math {

using Quat = Eigen::Quaterniond;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

inline constexpr double kPi = 3.14159265358979323846;

inline Vector3d e_z() { return Vector3d::UnitZ(); }

/// Quaternion from its scalar-first components (the only sanctioned way to build one from numbers).
inline Quat quat(double w, double x, double y, double z) { return Quat(w, x, y, z); }

/// Pure quaternion [0; v].
inline Quat pure(const Vector3d& v) { return Quat(0.0, v.x(), v.y(), v.z()); }

/// Scalar-first 4-vector [w, x, y, z] (for output and tests; never feed it back to Eigen's Quaternion).
inline Vector4d to_wxyz(const Quat& q) { return Vector4d(q.w(), q.x(), q.y(), q.z()); }

/// R(q) of SPEC §0, written out (valid for unit q). Equal to q.toRotationMatrix() for unit q.
inline Matrix3d rotation(const Quat& q) {
  const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
  Matrix3d R;
  R << 1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2),
      2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1),
      2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2);
  return R;
}

/// Third column of R(q): the body z axis (thrust direction) in inertial coordinates.
inline Vector3d body_z(const Quat& q) {
  const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
  return Vector3d(2 * (q1 * q3 + q0 * q2), 2 * (q2 * q3 - q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2));
}

/// 1/sqrt(n2) for a squared norm n2 > 0. Near 1 (|n2 − 1| < 1e-8: a unit quaternion after one
/// integration period, or one already normalised) by the series 1 − d/2 + 3d²/8, d = n2 − 1, whose
/// truncation (5/16)|d|³ < 4e-25 is far below an ulp: no square root and no division on the
/// sample loop's critical path. Otherwise 1/std::sqrt(n2).
inline double inverse_norm(double n2) {
  const double d = n2 - 1.0;
  if (std::abs(d) < 1e-8) return 1.0 + d * (-0.5 + 0.375 * d);
  return 1.0 / std::sqrt(n2);
}

/// q/|q| by inverse_norm (Eigen's normalized() takes a square root and divides each of the four
/// components). Within 1 ulp of q/|q| per component. Precondition: q ≠ 0 (Eigen's returns q unchanged
/// for q = 0; this returns NaN or inf).
inline Quat normalized(const Quat& q) {
  const double k = inverse_norm(q.squaredNorm());
  return Quat(q.w() * k, q.x() * k, q.y() * k, q.z() * k);
}

/// q_axis(a, θ) = [cos(θ/2); sin(θ/2) a], a a unit vector, θ in rad.
inline Quat q_axis(const Vector3d& a, double theta) {
  double s, c;
  sin_cos(0.5 * theta, s, c);
  return Quat(c, s * a.x(), s * a.y(), s * a.z());
}

/// q_z(ψ): rotation by ψ [rad] about the inertial z axis.
inline Quat q_z(double psi) { return Quat(std::cos(0.5 * psi), 0.0, 0.0, std::sin(0.5 * psi)); }

/// p_between(a, b): the minimal rotation taking unit a to unit b (R(p) a = b).
/// Precondition: a·b > −1 (undefined for antiparallel vectors).
inline Quat p_between(const Vector3d& a, const Vector3d& b) {
  const double c = a.dot(b);
  const Vector3d axis = a.cross(b);
  const double k = 1.0 / std::sqrt(2.0 * (1.0 + c));
  return Quat((1.0 + c) * k, axis.x() * k, axis.y() * k, axis.z() * k);
}

/// p_min(n) = p_between(e_z, n) = [1+n_z, −n_y, n_x, 0]/sqrt(2(1+n_z)) — paper (32). Precondition n_z > −1.
inline Quat p_min(const Vector3d& n) {
  const double k = 1.0 / std::sqrt(2.0 * (1.0 + n.z()));
  return Quat((1.0 + n.z()) * k, -n.y() * k, n.x() * k, 0.0);
}

/// wrap(α) = α − 2π floor((α + π)/(2π)) ∈ [−π, π).
inline double wrap(double alpha) {
  return alpha - 2.0 * kPi * std::floor((alpha + kPi) / (2.0 * kPi));
}

/// heading(q) = 2 atan2(q3, q0): the twist of q about inertial z (not the ZYX yaw); range (−2π, 2π].
inline double heading(const Quat& q) { return 2.0 * std::atan2(q.z(), q.w()); }

/// sin and cos of ψ − heading(q) without the atan2: with φ = atan2(q3, q0), (cos 2φ, sin 2φ) =
/// (q0² − q3², 2 q0 q3)/(q0² + q3²); heading(q) = 0 when q0 = q3 = 0, as atan2(0, 0) = 0. Equal to
/// std::sin/std::cos(psi − heading(q)) up to rounding, for either sign of q.
inline void heading_error_sin_cos(const Quat& q, double psi, double& sin_e, double& cos_e) {
  const double w = q.w(), z = q.z(), r2 = w * w + z * z;
  const double inv_r2 = r2 > 0.0 ? 1.0 / r2 : 0.0;
  const double cos_h = r2 > 0.0 ? (w * w - z * z) * inv_r2 : 1.0;
  const double sin_h = 2.0 * w * z * inv_r2;
  double sin_p, cos_p;
  sin_cos(psi, sin_p, cos_p);
  sin_e = sin_p * cos_h - cos_p * sin_h;
  cos_e = cos_p * cos_h + sin_p * sin_h;
}

/// Rotation angle of a unit quaternion in [0, π] (sign-invariant: q and −q give the same angle).
inline double rotation_angle(const Quat& q) {
  const double v = q.vec().norm();
  return 2.0 * std::atan2(v, std::abs(q.w()));
}

/// The test rotation_angle(q) <= θ for a fixed θ [rad], without the atan2 (for per-sample checks):
/// 2 atan2(|q_v|, |q0|) <= θ  <=>  |q_v| <= tan(θ/2) |q0| for θ < π; θ >= π admits every finite q.
/// A NaN quaternion never satisfies it.
class AngleBound {
 public:
  explicit AngleBound(double theta) : any_(!(0.5 * theta < 0.5 * kPi)), tan_half_(any_ ? 0.0 : std::tan(0.5 * theta)) {}
  bool holds(const Quat& q) const {
    const double v = q.vec().norm(), w = std::abs(q.w());
    return any_ ? !std::isnan(v) && !std::isnan(w) : v <= tan_half_ * w;
  }

 private:
  bool any_;
  double tan_half_;
};

/// Tilt of the body z axis from inertial z, in [0, π] rad.
inline double tilt_angle(const Quat& q) {
  const double c = body_z(q).z();
  return std::acos(std::clamp(c, -1.0, 1.0));
}

/// Skew-symmetric cross-product matrix [v]× (so [v]× w = v × w).
inline Matrix3d skew(const Vector3d& v) {
  Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace quadsim::math
