// PX4 ControlMath::bodyzToAttitude and AttitudeControl::update in quadsim's frames (see the header).
#include "quadsim/control/px4/attitude_control.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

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

namespace {

/// body_z_to_attitude with sin ψ_sp and cos ψ_sp given.
AttitudeSetpoint body_z_to_attitude(const Eigen::Vector3d& u_W, double sin_psi, double cos_psi, double thrust_unit) {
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

}  // namespace

AttitudeSetpoint body_z_to_attitude(const Eigen::Vector3d& u_W, double psi_sp, double thrust_unit) {
  double sin_psi, cos_psi;
  math::sin_cos(psi_sp, sin_psi, cos_psi);
  return body_z_to_attitude(u_W, sin_psi, cos_psi, thrust_unit);
}

WeightedYawSeries::WeightedYawSeries(double w) {
  // E(t) = exp(i F(t)), F = (w/2) atan t = Σ f_n t^n: from E' = i F' E, n e_n = i Σ_{k=1..n} k f_k e_{n−k};
  // Re E = cos F has the even powers, Im E = sin F the odd ones.
  constexpr int kN = 2 * kTerms;
  double f[kN + 1] = {};
  for (int k = 0; 2 * k + 1 <= kN; ++k) f[2 * k + 1] = 0.5 * w * (k % 2 ? -1.0 : 1.0) / (2 * k + 1);
  std::complex<double> e[kN + 1];
  e[0] = 1.0;
  for (int n = 1; n <= kN; ++n) {
    std::complex<double> acc = 0.0;
    for (int k = 1; k <= n; ++k) acc += static_cast<double>(k) * f[k] * e[n - k];
    e[n] = std::complex<double>(0.0, 1.0) * acc / static_cast<double>(n);
  }
  for (int j = 0; j <= kTerms; ++j) c_[j] = e[2 * j].real();
  for (int j = 0; j < kTerms; ++j) s_[j] = e[2 * j + 1].imag();
}

void WeightedYawSeries::eval(double t, double& s, double& c) const {
  // For |t| ≤ 1/32 the first omitted terms are below 2^-60 relative. Estrin's scheme: a shorter
  // dependency chain than Horner's.
  static_assert(kTerms == 6, "written out for 6 sine and 7 cosine terms");
  const double t2 = t * t, t4 = t2 * t2, t8 = t4 * t4;
  c = (c_[0] + c_[1] * t2) + t4 * (c_[2] + c_[3] * t2) + t8 * ((c_[4] + c_[5] * t2) + t4 * c_[6]);
  s = t * ((s_[0] + s_[1] * t2) + t4 * (s_[2] + s_[3] * t2) + t8 * (s_[4] + s_[5] * t2));
}

AttitudeControl::AttitudeControl(const AttitudeControlParams& params)
    : p_(params), gain_(params.p), yaw_series_(std::clamp(params.yaw_weight, 0.0, 1.0)) {
  // AttitudeControl::setProportionalGain: compensate the yaw weight's rescaling of the output.
  yaw_w_ = std::clamp(p_.yaw_weight, 0.0, 1.0);
  if (yaw_w_ > 1e-4) gain_.z() /= yaw_w_;
  half_yaw_w_ = 0.5 * yaw_w_;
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
  return rate_setpoint(q, 2.0 * qe.vec(), yawspeed_sp, qd_red, qd_w, antiparallel, terms);
}

Eigen::Vector3d AttitudeControl::rate_setpoint(const math::Quat& q, const Eigen::Vector3d& e_B, double yawspeed_sp,
                                               const math::Quat& qd_red, const math::Quat& qd_w, bool antiparallel,
                                               AttitudeControlTerms* terms) const {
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

Eigen::Vector3d AttitudeControl::update(const math::Quat& q_WB, const Eigen::Vector3d& u_W, double psi_sp,
                                        double yawspeed_sp, double thrust_unit, AttitudeSetpoint& sp,
                                        AttitudeControlTerms* terms) const {
  const math::Quat& q = q_WB;
  const Eigen::Vector3d& u = u_W;
  double sin_psi, cos_psi;
  math::sin_cos(psi_sp, sin_psi, cos_psi);
  // PX4's two steps, rewritten so that ω_sp does not wait for q_sp (their serial chain of square roots,
  // divisions and quaternion products is the latency of a sample). In body axes (A = R(q)^T, d = A b3) the
  // shortest arc is p = q⁻¹ ⊗ arc ⊗ q = [1 + d_z; −d_y; d_x; 0]/sqrt(2(1 + d_z)), and q_mix = p⁻¹ ⊗ q⁻¹ ⊗ q_sp
  // = [cos φ; 0; 0; sin φ] with (cos 2φ, sin 2φ) = (R(p) e_x · A b1, R(p) e_y · A b1). Times the positive
  // n²(1 + d_z)|y_C × u| (n = ‖u‖, b1 ∝ y_C × u) these are polynomials X, Y in A u and A (y_C × u): 2φ =
  // atan2(Y, X), q⁻¹ ⊗ q_weighted = p ⊗ [cos wφ; 0; 0; sin wφ] and q⁻¹ ⊗ q_sp = p ⊗ [cos φ; 0; 0; sin φ].
  // Used where bodyzToAttitude takes u itself with b3 up and not horizontal, the tilt error is below 120°
  // (PX4's antiparallel test and shortest_arc's 180° branch cannot apply) and the yaw error not within
  // 0.6° of 180° (canonical() keeps q_mix's sign, q_e's is then positive, and PX4's weighting equals the
  // atan2 form); elsewhere PX4's steps as written. 1e-60 < ‖u‖² < 1e60 keeps X, Y (degree 4 in u) finite.
  const double n2 = u.squaredNorm();
  if (thrust_unit > 0.0 && n2 >= kFltEpsilon * (thrust_unit * thrust_unit) && u.z() > 0.0 && n2 > 1e-60 &&
      n2 < 1e60) {
    const Eigen::Matrix3d A = math::rotation(q).transpose();
    const Eigen::Vector3d d = A * u;                                            // n b3 in body axes
    const Eigen::Vector3d r = A * Eigen::Vector3d(-sin_psi, cos_psi, 0.0).cross(u);  // ∝ b1 in body axes
    const double n = std::sqrt(n2);
    const double s = n + d.z();  // n (1 + d_z)
    if (u.z() >= 1e-6 * n && s > 0.5 * n) {
      const double sn = s * n, dxy = d.x() * d.y();
      const double X = (sn - d.x() * d.x()) * r.x() - dxy * r.y() - d.x() * s * r.z();
      const double Y = (sn - d.y() * d.y()) * r.y() - dxy * r.x() - d.y() * s * r.z();
      if (X > 0.0 || Y * Y > 1e-4 * (X * X)) {
        const double k = 1.0 / std::sqrt(2.0 * n * s);
        const double p0 = s * k, p1 = -d.y() * k, p2 = d.x() * k;
        double sh, ch;  // sin and cos of w φ = (w/2)·atan2(Y, X)
        if (X > 0.0 && std::abs(Y) <= WeightedYawSeries::kMaxT * X) yaw_series_.eval(Y / X, sh, ch);
        else math::sin_cos(half_yaw_w_ * std::atan2(Y, X), sh, ch);
        const math::Quat qe = math::quat(p0 * ch, ch * p1 + sh * p2, ch * p2 - sh * p1, p0 * sh);
        // The setpoint itself (off ω_sp's chain): cos φ, sin φ ∝ (ρ + X, Y), ρ = ‖(X, Y)‖.
        const double rho = std::sqrt(X * X + Y * Y), c_num = rho + X;
        const double kh = 1.0 / std::sqrt(2.0 * rho * c_num);
        const double c_phi = c_num * kh, s_phi = Y * kh;
        sp = AttitudeSetpoint{};
        sp.q_sp_WB =
            canonical(q * math::quat(p0 * c_phi, c_phi * p1 + s_phi * p2, c_phi * p2 - s_phi * p1, p0 * s_phi));
        math::Quat qd_red = math::Quat::Identity(), qd_w = math::Quat::Identity();
        if (terms) {
          qd_red = q * math::quat(p0, p1, p2, 0.0);
          qd_w = q * qe;
        }
        return rate_setpoint(q, 2.0 * qe.vec(), yawspeed_sp, qd_red, qd_w, false, terms);
      }
    }
  }
  sp = body_z_to_attitude(u, sin_psi, cos_psi, thrust_unit);
  return update(q, sp.q_sp_WB, yawspeed_sp, terms);
}

}  // namespace quadsim::control::px4
