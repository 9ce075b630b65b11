// PX4 ControlMath::bodyzToAttitude and AttitudeControl::update in quadsim's frames (see the header).
#include "quadsim/control/px4/attitude_control.hpp"

#include <algorithm>
#include <cmath>

namespace quadsim::control::px4 {

namespace {
constexpr double kFltEpsilon = 1.1920929e-7;  // FLT_EPSILON, PX4's threshold (it computes in float)
}

math::Quat canonical(const math::Quat& q) {
  const double c[4] = {q.w(), q.x(), q.y(), q.z()};
  for (double ci : c) {
    if (std::abs(ci) > kFltEpsilon) {
      const double s = ci > 0.0 ? 1.0 : -1.0;
      return math::quat(s * q.w(), s * q.x(), s * q.y(), s * q.z());
    }
  }
  return q;
}

math::Quat shortest_arc(const Eigen::Vector3d& src, const Eigen::Vector3d& dst) {
  // matrix::Quaternion(src, dst, eps = 1e-5).
  Eigen::Vector3d cr = src.cross(dst);
  const double dt = src.dot(dst);
  double w;
  if (cr.squaredNorm() < 1e-10 && dt < 0.0) {  // ‖src × dst‖ < 1e-5, without the square root
    // 180°: rotate about an axis orthogonal to src, built from src's smallest component.
    const Eigen::Vector3d a = src.cwiseAbs();
    Eigen::Vector3d e;
    if (a.x() < a.y()) e = a.x() < a.z() ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    else e = a.y() < a.z() ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
    w = 0.0;
    cr = src.cross(e);
  } else {
    w = dt + std::sqrt(src.squaredNorm() * dst.squaredNorm());
  }
  return math::quat(w, cr.x(), cr.y(), cr.z()).normalized();
}

math::Quat weighted_yaw(const math::Quat& q_mix, double w) {
  // PX4: Quatf(cos(w·acos(q0)), 0, 0, sin(w·asin(q3))), q0 and q3 clamped to [−1, 1]. q_mix is a rotation
  // about z, [cos φ; 0; 0; sin φ], made canonical (q0 > 0 unless |q0| ≤ FLT_EPSILON). For q0 ≥ 0 and
  // φ = atan2(q3, q0) ∈ [−π/2, π/2]: acos(q0) = |φ| and asin(q3) = φ, and cos is even, so the
  // setpoint is [cos wφ; 0; 0; sin wφ]: one atan2 and one sin/cos pair instead of acos, asin, cos and sin.
  const double q0 = q_mix.w(), q3 = q_mix.z();
  if (q0 >= 0.0) {
    double s, c;
    math::sin_cos(w * std::atan2(q3, q0), s, c);
    return math::quat(c, 0.0, 0.0, s);
  }
  // q0 < 0 (a yaw error within FLT_EPSILON of 180°, or a non-canonical argument): there asin(q3) = π − φ
  // differs from φ, so PX4's formula is evaluated as it is written.
  const double c0 = std::clamp(q0, -1.0, 1.0);
  const double c3 = std::clamp(q3, -1.0, 1.0);
  return math::quat(std::cos(w * std::acos(c0)), 0.0, 0.0, std::sin(w * std::asin(c3)));
}

AttitudeSetpoint body_z_to_attitude(const Eigen::Vector3d& u_W, double psi_sp, double thrust_unit) {
  AttitudeSetpoint out;
  // v: a positive multiple of PX4's body_z = u / thrust_unit. For thrust_unit > 0 the test
  // ‖u/unit‖² < FLT_EPSILON is ‖u‖² < FLT_EPSILON·unit², and u itself has the direction of u/unit, so the
  // division is only needed for the guard's level vector (or for a thrust_unit that is not > 0).
  Eigen::Vector3d v;
  if (thrust_unit > 0.0 && u_W.squaredNorm() >= kFltEpsilon * (thrust_unit * thrust_unit)) {
    v = u_W;
  } else {
    v = u_W / thrust_unit;
    if (v.squaredNorm() < kFltEpsilon) {  // "zero vector, no direction, set safe level value"
      v.z() = 1.0;
      out.zero_thrust_guard = true;
    }
  }
  const Eigen::Vector3d b3 = v.normalized();
  double sin_psi, cos_psi;
  math::sin_cos(psi_sp, sin_psi, cos_psi);
  const Eigen::Vector3d y_C(-sin_psi, cos_psi, 0.0);  // desired heading, rotated by π/2
  // normalize(y_C × b3) = normalize(y_C × v) (b3 = v/‖v‖): b1 does not wait for b3's normalisation.
  Eigen::Vector3d b1 = y_C.cross(v);
  if (b3.z() < 0.0) b1 = -b1;  // keep the nose to the front while inverted
  if (std::abs(b3.z()) < 1e-6) {  // thrust in the horizontal plane: x_B down, heading unused
    b1 = Eigen::Vector3d(0.0, 0.0, -1.0);
    out.horizontal_thrust = true;
  }
  b1.normalize();
  const Eigen::Vector3d b2 = b3.cross(b1);
  Eigen::Matrix3d R;
  R.col(0) = b1;
  R.col(1) = b2;
  R.col(2) = b3;
  // R is orthonormal to rounding, so Quat(R) is unit to rounding: math::normalized takes its series
  // branch there (no square root, no division), within 1 ulp of Eigen's normalized().
  out.q_sp_WB = canonical(math::normalized(math::Quat(R)));
  return out;
}

AttitudeControl::AttitudeControl(const AttitudeControlParams& params) : p_(params), gain_(params.p) {
  // AttitudeControl::setProportionalGain: compensate the yaw weight's rescaling of the output.
  yaw_w_ = std::clamp(p_.yaw_weight, 0.0, 1.0);
  if (yaw_w_ > 1e-4) gain_.z() /= yaw_w_;
}

Eigen::Vector3d AttitudeControl::update(const math::Quat& q_WB, const math::Quat& q_sp_WB, double yawspeed_sp,
                                        AttitudeControlTerms* terms) const {
  const math::Quat& q = q_WB;
  const math::Quat& qd = q_sp_WB;
  // Reduced desired attitude: rotate the current attitude by the shortest arc between the body z axes
  // (both in W, hence a left multiplication of q).
  const Eigen::Vector3d e_z = math::body_z(q);
  const Eigen::Vector3d e_z_d = math::body_z(qd);
  math::Quat qd_red = shortest_arc(e_z, e_z_d);
  bool antiparallel = false;
  if (std::abs(qd_red.x()) > 1.0 - 1e-5 || std::abs(qd_red.y()) > 1.0 - 1e-5) {
    // Vehicle and thrust exactly opposite: full attitude control gives no yaw input anyway.
    qd_red = qd;
    antiparallel = true;
  } else {
    qd_red = qd_red * q;
  }
  // qd = qd_red ⊗ q_dyaw; scale the yaw rotation's half angle by w and recombine.
  const math::Quat q_mix = canonical(qd_red.conjugate() * qd);
  const math::Quat q_yaw = weighted_yaw(q_mix, yaw_w_);
  const math::Quat qd_w = qd_red * q_yaw;
  // Quaternion P law: q_e = q⁻¹ ⊗ qd_w rotates q to qd_w; 2 sin(α/2)·axis with the shortest sign.
  const math::Quat qe = canonical(q.conjugate() * qd_w);
  const Eigen::Vector3d e_B = 2.0 * qe.vec();
  Eigen::Vector3d rate_sp = e_B.cwiseProduct(gain_);
  // Yaw-rate feed-forward: W z axis in body coordinates times ψ̇_sp (q.inversed().dcm_z()), i.e. the
  // third row of R(q), written out as math::rotation writes it (the other six entries are not needed).
  {
    const double q0 = q.w(), q1 = q.x(), q2 = q.y(), q3 = q.z();
    const Eigen::Vector3d z_B(2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2));
    rate_sp += z_B * yawspeed_sp;
  }
  bool limited = false;
  for (int i = 0; i < 3; ++i) {
    const double c = std::clamp(rate_sp[i], -p_.rate_max[i], p_.rate_max[i]);
    limited = limited || c != rate_sp[i];
    rate_sp[i] = c;
  }
  if (terms) {
    terms->q_red_WB = qd_red;
    terms->q_weighted_WB = qd_w;
    terms->e_B = e_B;
    terms->antiparallel = antiparallel;
    terms->rate_limited = limited;
  }
  return rate_sp;
}

}  // namespace quadsim::control::px4
