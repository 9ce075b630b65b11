// DT trajectory shaping — SPEC.md §3 (D13).
#include "quadsim/control/dt_shaping.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadsim::control {
namespace {

using Eigen::Matrix4d;
using Eigen::Vector3d;
using Eigen::Vector4d;

}  // namespace

DtShaping DtShaping::build(const DtShapingParams& params, const DesiredSignals& r0,
                           const Vector3d& x0_W, const Vector3d& v0_W, const math::Quat& q0_WB,
                           const Vector3d& w0_B, double gravity, bool explicit_attitude_mode) {
  DtShaping dt;
  if (!params.enabled) return dt;
  if (!(std::isfinite(params.a) && params.a > 0.0))
    throw std::invalid_argument("dt_shaping: a must be > 0");
  if (!(std::isfinite(params.s0) && params.s0 >= 0.0))
    throw std::invalid_argument("dt_shaping: s0 must be >= 0 (0 means g)");
  if (!(std::isfinite(gravity) && gravity > 0.0))
    throw std::invalid_argument("dt_shaping: gravity must be > 0");

  const double a = params.a;
  const double s0 = params.s0 > 0.0 ? params.s0 : gravity;
  const math::Matrix3d R0 = math::rotation(q0_WB);
  const Vector3d n0 = R0.col(2);  // b3₀
  const Vector3d ez = math::e_z();

  // Initial conditions D0..D3 of δ (columns) for x, y, z and ψ (rows).
  Matrix4d D = Matrix4d::Zero();
  const Vector3d j_star = params.rate_matched ? Vector3d(s0 * R0 * w0_B.cross(ez)) : Vector3d::Zero();
  D.block<3, 1>(0, 0) = x0_W - r0.x;
  D.block<3, 1>(0, 1) = v0_W - r0.v;
  D.block<3, 1>(0, 2) = s0 * n0 - gravity * ez - r0.a;
  D.block<3, 1>(0, 3) = j_star - r0.j;

  double psi_dot_star = 0.0;
  if (params.rate_matched) {
    const Vector3d W0 = R0 * w0_B;  // Ω0, inertial
    psi_dot_star = n0.dot(W0);      // twist rate s of q_d that gives Ω_d(0) = Ω0
    if (explicit_attitude_mode) {
      // Mode E: ψ̇_d = s + h/(1+n_z) (heading rate of p_min(n) ⊗ q_z(ψ)); singular at n0_z = −1.
      const Vector3d n0_dot = W0.cross(n0);
      const double h0 = n0.x() * n0_dot.y() - n0.y() * n0_dot.x();
      psi_dot_star += h0 / (1.0 + n0.z());
    }
  }
  // heading() has range (−2π, 2π] and is sign-dependent: wrap so q0 and −q0 agree.
  D(3, 0) = math::wrap(math::heading(q0_WB) - r0.psi);
  D(3, 1) = psi_dot_star - r0.psi_dot;
  D(3, 2) = -r0.psi_ddot;
  D(3, 3) = 0.0;

  // P's coefficients from δ⁽ᵏ⁾(0) = D_k (SPEC §3).
  Matrix4d& c = dt.c_;
  c.col(0) = D.col(0);
  c.col(1) = D.col(1) + a * c.col(0);
  c.col(2) = (D.col(2) + 2 * a * c.col(1) - a * a * c.col(0)) / 2;
  c.col(3) = (D.col(3) + 6 * a * c.col(2) - 3 * a * a * c.col(1) + a * a * a * c.col(0)) / 6;

  // δ⁽ᵏ⁾ e^{at} = Σ_j C(k,j) (−a)^{k−j} P⁽ʲ⁾(t), P⁽ʲ⁾(t) = Σ_p c_{p+j} (p+j)!/p! t^p.
  const double binom[5][5] = {{1, 0, 0, 0, 0}, {1, 1, 0, 0, 0}, {1, 2, 1, 0, 0}, {1, 3, 3, 1, 0}, {1, 4, 6, 4, 1}};
  const double fact[4] = {1, 1, 2, 6};
  for (int k = 0; k <= 4; ++k)
    for (int j = 0; j <= std::min(k, 3); ++j) {
      const double w = binom[k][j] * std::pow(-a, k - j);
      for (int p = 0; p + j <= 3; ++p) dt.poly_[k].col(p) += w * fact[p + j] / fact[p] * c.col(p + j);
    }

  dt.enabled_ = true;
  dt.a_ = a;
  return dt;
}

namespace {
// δ⁽ᵏ⁾(t) for k = 0..4 (rows x, y, z, ψ) from the expanded cubics: five Horner evaluations, one exp.
inline void blend_terms(const Matrix4d (&poly)[5], double a, double t, Vector4d (&dk)[5]) {
  const double e = std::exp(-a * t);
  for (int k = 0; k < 5; ++k) {
    const Matrix4d& A = poly[k];
    dk[k] = e * (A.col(0) + t * (A.col(1) + t * (A.col(2) + t * A.col(3))));
  }
}
}  // namespace

DesiredSignals DtShaping::blend(double t) const noexcept {
  DesiredSignals d;
  if (!enabled_) return d;
  Vector4d dk[5];
  blend_terms(poly_, a_, t, dk);
  d.x = dk[0].head<3>();
  d.v = dk[1].head<3>();
  d.a = dk[2].head<3>();
  d.j = dk[3].head<3>();
  d.s = dk[4].head<3>();
  d.psi = dk[0][3];
  d.psi_dot = dk[1][3];
  d.psi_ddot = dk[2][3];
  return d;
}

DesiredSignals DtShaping::apply(const DesiredSignals& r, double t) const noexcept {
  if (!enabled_) return r;
  // The blend is added in place (same sums as r + blend(t), without the intermediate signals).
  Vector4d dk[5];
  blend_terms(poly_, a_, t, dk);
  DesiredSignals d = r;
  d.x += dk[0].head<3>();
  d.v += dk[1].head<3>();
  d.a += dk[2].head<3>();
  d.j += dk[3].head<3>();
  d.s += dk[4].head<3>();
  d.psi += dk[0][3];
  d.psi_dot += dk[1][3];
  d.psi_ddot += dk[2][3];
  return d;
}

double dt_min_thrust_bound(double s0, double g, double tilt0) {
  const double d2 = s0 * s0 + g * g - 2.0 * g * s0 * std::cos(tilt0);  // ‖s0 b3₀ − g e_z‖²
  if (d2 <= 0.0) return g;  // s0 = g, θ0 = 0: the path is the point g e_z
  return g * s0 * std::sin(tilt0) / std::sqrt(d2);
}

}  // namespace quadsim::control
