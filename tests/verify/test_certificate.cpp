// Lyapunov certificate tests: SPEC §7 numbers, a hand-derived closed-form P, the V̇ ≤ −γV claim checked on (36)
// directly, Q scaling (D15) and gain validation. Expected values never come from the code under test.
#include <catch2/catch.hpp>

#include <cmath>
#include <complex>
#include <cstdint>
#include <unsupported/Eigen/MatrixFunctions>

#include "quadsim/verify/certificate.hpp"

using namespace quadsim::verify;
using Eigen::Matrix2d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace {

KangGains sim_gains(bool position = false) {
  KangGains g;
  g.K_v = Vector3d::Constant(2.5);
  g.K_x = Vector3d::Constant(4.0);
  g.K_i = Vector3d::Constant(position ? 2.0 : 0.0);
  g.k_q = 1.9684;
  g.lambda_q = 0.125;
  g.lambda_u = 0.3426;
  g.K_omega = Vector3d::Constant(0.2263);
  g.inertia = Vector3d(0.0181, 0.0181, 0.0362);
  return g;
}

KangGains impl_gains(bool position = false) {
  KangGains g = sim_gains(position);
  g.k_q = 0.8846;
  g.lambda_q = 0.012;
  g.lambda_u = 0.0343;
  g.K_omega = Vector3d::Constant(0.0663);
  g.inertia = Vector3d(0.01267, 0.01239, 0.02359);
  return g;
}

// Hand solution of the per-axis 2×2 Lyapunov equation AᵀP + PA + diag(q1, q2) = 0, A = [[0, 1], [−k_x, −k_v]]:
//   (1,1): −2 k_x p12 + q1 = 0;  (2,2): 2 p12 − 2 k_v p22 + q2 = 0;  (1,2): p11 − k_v p12 − k_x p22 = 0.
Matrix2d closed_form_P(double k_x, double k_v, double q1 = 1.0, double q2 = 1.0) {
  const double p12 = q1 / (2.0 * k_x);
  const double p22 = (2.0 * p12 + q2) / (2.0 * k_v);
  const double p11 = k_v * p12 + k_x * p22;
  Matrix2d P;
  P << p11, p12, p12, p22;
  return P;
}

// Per-axis block of P: axis a occupies indices a, a+3 (, a+6) of e.
MatrixXd axis_block(const MatrixXd& P, int a) {
  const int nb = static_cast<int>(P.rows()) / 3;
  MatrixXd S(nb, nb);
  for (int i = 0; i < nb; ++i)
    for (int j = 0; j < nb; ++j) S(i, j) = P(3 * i + a, 3 * j + a);
  return S;
}

bool message_contains(const KangGains& g, const std::string& needle) {
  try {
    certify(g);
  } catch (const std::invalid_argument& e) {
    return std::string(e.what()).find(needle) != std::string::npos;
  }
  return false;
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& m : v)
    if (m.find(s) != std::string::npos) return true;
  return false;
}

// Deterministic uniform [−1, 1] (64-bit LCG), for sampling states.
struct Lcg {
  std::uint64_t s;
  double operator()() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  }
};

Vector3d rnd3(Lcg& r) {
  const double x = r(), y = r(), z = r();  // fixed evaluation order
  return {x, y, z};
}

// V of (34) and an upper bound of V̇ from (36) with the worst ũ allowed by Lemma 2 (‖ũ‖ ≤ 2ν‖q̃_v‖, aligned with
// BᵀPe). Written from the paper, independent of certify().
struct VPair {
  double V, Vdot;
};
VPair lyapunov_pair(const KangGains& g, const MatrixXd& P, const MatrixXd& B, const MatrixXd& Q, const Vector3d& wr,
                    double q0, const Vector3d& qv, const VectorXd& e, double nu) {
  const double V = 0.5 * wr.dot(g.inertia.asDiagonal() * wr) + 2.0 * g.k_q * (1.0 - q0) + e.dot(P * e);
  const VectorXd BtPe = B.transpose() * P * e;
  const double lam = g.lambda_q + g.lambda_u * nu * nu;
  const double cross = 2.0 * BtPe.norm() * 2.0 * nu * qv.norm();
  const double Vdot = -wr.dot(g.K_omega.asDiagonal() * wr) - lam * g.k_q * qv.squaredNorm() - e.dot(Q * e) + cross;
  return {V, Vdot};
}

}  // namespace

SCENARIO("Error dynamics follow SPEC §4's layout", "[verify][certificate]") {
  GIVEN("velocity-mode gains with distinct per-axis values") {
    KangGains g = sim_gains();
    g.K_x = Vector3d(4, 5, 6);
    g.K_v = Vector3d(2.5, 3, 3.5);
    const ErrorDynamics d = error_dynamics(g);
    THEN("e = [x̃; ṽ], A = [[0, I], [−K_x, −K_v]], B = [0; I], K = [K_x, K_v]") {
      REQUIRE_FALSE(d.position_mode);
      REQUIRE(d.dim == 6);
      MatrixXd A = MatrixXd::Zero(6, 6), B = MatrixXd::Zero(6, 3), K = MatrixXd::Zero(3, 6);
      for (int a = 0; a < 3; ++a) {
        A(a, 3 + a) = 1;
        A(3 + a, a) = -g.K_x[a];
        A(3 + a, 3 + a) = -g.K_v[a];
        B(3 + a, a) = 1;
        K(a, a) = g.K_x[a];
        K(a, 3 + a) = g.K_v[a];
      }
      CHECK(d.A == A);
      CHECK(d.B == B);
      CHECK(d.K == K);
    }
  }
  GIVEN("position-mode gains K_i = 2I") {
    const ErrorDynamics d = error_dynamics(sim_gains(true));
    THEN("e = [w; x̃; ṽ] and A's eigenvalues are the roots −0.742, −0.879 ± 1.387j of s³ + 2.5s² + 4s + 2") {
      REQUIRE(d.position_mode);
      REQUIRE(d.dim == 9);
      for (int a = 0; a < 3; ++a) {
        CHECK(d.A(a, 3 + a) == 1);
        CHECK(d.A(3 + a, 6 + a) == 1);
        CHECK(d.A(6 + a, a) == -2.0);
        CHECK(d.A(6 + a, 3 + a) == -4.0);
        CHECK(d.A(6 + a, 6 + a) == -2.5);
        CHECK(d.K(a, a) == 2.0);
        CHECK(d.K(a, 3 + a) == 4.0);
        CHECK(d.K(a, 6 + a) == 2.5);
        CHECK(d.B(6 + a, a) == 1);
      }
      CHECK(d.A.cwiseAbs().sum() == Approx(3 * (1 + 1 + 2 + 4 + 2.5)));  // nothing else is set
      const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(d.A).eigenvalues();
      int real = 0, cplx = 0;
      for (Eigen::Index i = 0; i < ev.size(); ++i) {
        if (std::abs(ev[i].imag()) < 1e-6) {
          CHECK(ev[i].real() == Approx(-0.742).margin(5e-4));
          ++real;
        } else {
          CHECK(ev[i].real() == Approx(-0.879).margin(5e-4));
          CHECK(std::abs(ev[i].imag()) == Approx(1.387).margin(5e-4));
          ++cplx;
        }
      }
      CHECK(real == 3);
      CHECK(cplx == 6);
    }
  }
}

SCENARIO("Velocity mode P matches SPEC §7 and the hand-derived closed form", "[verify][certificate]") {
  GIVEN("the simulation gains and Q = I") {
    const Certificate c = certify(sim_gains());
    THEN("each axis block is [[1.3125, 0.125], [0.125, 0.25]] and the axes are decoupled") {
      const Matrix2d Pcf = closed_form_P(4.0, 2.5);
      CHECK(Pcf(0, 0) == Approx(1.3125).epsilon(1e-12));  // the hand formula itself reproduces SPEC
      CHECK(Pcf(0, 1) == Approx(0.125).epsilon(1e-12));
      CHECK(Pcf(1, 1) == Approx(0.25).epsilon(1e-12));
      for (int a = 0; a < 3; ++a) CHECK((axis_block(c.P, a) - Pcf).cwiseAbs().maxCoeff() < 1e-13);
      MatrixXd coupled = c.P;
      for (int a = 0; a < 3; ++a)
        for (int i = 0; i < 2; ++i)
          for (int j = 0; j < 2; ++j) coupled(3 * i + a, 3 * j + a) = 0.0;
      CHECK(coupled.cwiseAbs().maxCoeff() < 1e-14);
    }
    THEN("the residual is at round-off, recomputed independently") {
      const MatrixXd A = c.dyn.A;
      CHECK((A.transpose() * c.P + c.P * A + MatrixXd::Identity(6, 6)).norm() < 1e-12);
      CHECK(c.residual < 1e-12);
    }
    THEN("η = 1, c = ‖PB‖ = 0.2795, 4c² = 0.3125") {
      CHECK(c.eta == Approx(1.0));
      CHECK(c.c == Approx(std::hypot(0.125, 0.25)).epsilon(1e-12));
      CHECK(c.c == Approx(0.2795).margin(5e-5));
      CHECK(c.four_c_sq == Approx(0.3125).epsilon(1e-12));
    }
  }
  GIVEN("distinct gains per axis and a diagonal non-identity Q") {
    KangGains g = sim_gains();
    g.K_x = Vector3d(1.0, 7.0, 0.3);
    g.K_v = Vector3d(0.5, 4.0, 9.0);
    VectorXd qd(6);
    qd << 2.0, 0.5, 3.0, 1.0, 0.25, 4.0;
    const Certificate c = certify(g, qd.asDiagonal().toDenseMatrix());
    THEN("every axis block matches the closed form") {
      for (int a = 0; a < 3; ++a)
        CHECK((axis_block(c.P, a) - closed_form_P(g.K_x[a], g.K_v[a], qd[a], qd[3 + a])).norm() <
              1e-12 * closed_form_P(g.K_x[a], g.K_v[a], qd[a], qd[3 + a]).norm());
      CHECK(c.eta == Approx(0.25));
    }
  }
}

SCENARIO("Position mode P matches SPEC §7", "[verify][certificate]") {
  const Certificate c = certify(sim_gains(true));
  MatrixXd expect(3, 3);
  expect << 1.953, 1.406, 0.25, 1.406, 2.504, 0.477, 0.25, 0.477, 0.391;
  for (int a = 0; a < 3; ++a) CHECK((axis_block(c.P, a) - expect).cwiseAbs().maxCoeff() < 5e-4);
  CHECK((c.dyn.A.transpose() * c.P + c.P * c.dyn.A + MatrixXd::Identity(9, 9)).norm() < 1e-12);
  CHECK(c.residual < 1e-12);
  CHECK(c.lambda_min_P > 0.0);
  CHECK(c.c == Approx(0.6650).margin(5e-5));
  CHECK(c.four_c_sq == Approx(1.7688).margin(5e-5));
}

SCENARIO("Theorem 2 gain condition and Theorem 1 rates for the paper's gain sets (SPEC §7)", "[verify][certificate]") {
  GIVEN("the simulation gains") {
    const Certificate v = certify(sim_gains()), p = certify(sim_gains(true));
    CHECK(v.gain_lhs == Approx(0.6744).margin(5e-5));
    CHECK(v.gain_lhs == Approx(1.9684 * 0.3426).epsilon(1e-12));
    CHECK(v.gain_condition);
    CHECK(v.gain_ratio == Approx(2.16).margin(5e-3));
    CHECK(v.lambda_u_min == Approx(0.159).margin(5e-4));
    CHECK_FALSE(p.gain_condition);
    CHECK(p.gain_ratio == Approx(0.38).margin(5e-3));
    CHECK(p.lambda_u_min == Approx(0.899).margin(5e-4));
    CHECK(v.attitude_rate == Approx(12.50).margin(5e-3));
    CHECK(v.alpha_printed == Approx(0.125));
    CHECK(v.alpha_corrected == Approx(0.0625));
    THEN("γ = min(12.5, λ_q/2, 0.404) = 0.0625 in velocity mode; no γ in position mode") {
      CHECK(v.rate_e == Approx(0.404).margin(5e-4));
      CHECK(v.gamma == Approx(0.0625).epsilon(1e-12));
      CHECK(p.gamma == 0.0);
      CHECK(p.rate_e < 0.0);
    }
  }
  GIVEN("the implementation gains") {
    const Certificate v = certify(impl_gains()), p = certify(impl_gains(true));
    CHECK(v.gain_lhs == Approx(0.0303).margin(5e-5));
    CHECK_FALSE(v.gain_condition);
    CHECK(v.gain_ratio == Approx(0.097).margin(5e-4));
    CHECK(v.lambda_u_min == Approx(0.353).margin(5e-4));
    CHECK_FALSE(p.gain_condition);
    CHECK(p.gain_ratio == Approx(0.017).margin(5e-4));
    CHECK(p.lambda_u_min == Approx(2.00).margin(5e-3));
    CHECK(v.attitude_rate == Approx(5.62).margin(5e-3));
    CHECK(v.alpha_printed == Approx(0.012));
    CHECK(v.alpha_corrected == Approx(0.006));
    CHECK(v.gamma == 0.0);
    CHECK(v.omega_tilde_bound_qtilde0 == 0.0);
  }
}

SCENARIO("V̇ ≤ −γV holds on (36) with Lemma 2's worst ũ, and γ is tight where it should be", "[verify][certificate]") {
  const auto check_rate = [](const KangGains& g, double tight_rate_e) {
    const Certificate c = certify(g);
    REQUIRE(c.gain_condition);
    const MatrixXd& P = c.P;
    const MatrixXd& B = c.dyn.B;
    Lcg rnd{42};
    double worst = std::numeric_limits<double>::infinity();  // min over samples of −V̇/V
    for (int k = 0; k < 20000; ++k) {
      const Vector3d wr = (k % 4 == 0) ? Vector3d::Zero() : Vector3d(3.0 * rnd3(rnd));
      VectorXd e(c.dyn.dim);
      for (int i = 0; i < e.size(); ++i) e[i] = (k % 5 == 0) ? 0.0 : rnd();
      const double q0 = (k % 7 == 0) ? 0.0 : 0.5 * (rnd() + 1.0);  // q̃0 ∈ [0, 1] (between flips)
      const Vector3d axis = rnd3(rnd).normalized();
      const Vector3d qv = std::sqrt(1.0 - q0 * q0) * axis;
      const double s = qv.norm(), bte = (B.transpose() * P * e).norm();
      // Random ν, and the worst ν* = 2‖BᵀPe‖/(λ_u k_q ‖q̃_v‖) that maximises the cross term net of λ_u ν².
      const double nu = (k % 2 == 0 || s == 0.0 || bte == 0.0) ? 20.0 * std::abs(rnd())
                                                                : 2.0 * bte / (g.lambda_u * g.k_q * s);
      const VPair vp = lyapunov_pair(g, P, B, c.Q, wr, q0, qv, e, nu);
      if (vp.V > 0.0) worst = std::min(worst, -vp.Vdot / vp.V);
    }
    CHECK(worst >= c.gamma * (1.0 - 1e-12));
    CHECK(worst >= c.gamma_refined * (1.0 - 1e-12));
    // Tightness of the attitude part: e = 0, ω̃_r = 0, q̃0 = 0, ν → 0 gives exactly −V̇/V = λ_q/2 (the printed λ_q
    // would be violated here, D7).
    const VPair att = lyapunov_pair(g, P, B, c.Q, Vector3d::Zero(), 0.0, Vector3d::UnitX(),
                                    VectorXd::Zero(c.dyn.dim), 0.0);
    CHECK(-att.Vdot / att.V == Approx(0.5 * g.lambda_q).epsilon(1e-12));
    // Tightness of the refined e-rate: e along the worst generalised eigenvector, q̃_v → 0 with ν‖q̃_v‖ held at the
    // worst b*: −V̇/V → rate_e_refined.
    const Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> ges(
        c.Q - (4.0 / (g.lambda_u * g.k_q)) * P * B * B.transpose() * P, P);
    const VectorXd e = ges.eigenvectors().col(0);
    const double s = 1e-5, q0 = std::sqrt(1.0 - s * s);
    const double nu = 2.0 * (B.transpose() * P * e).norm() / (g.lambda_u * g.k_q * s);
    const VPair ep = lyapunov_pair(g, P, B, c.Q, Vector3d::Zero(), q0, Vector3d(s, 0, 0), e, nu);
    CHECK(-ep.Vdot / ep.V == Approx(c.rate_e_refined).epsilon(1e-6));
    CHECK(c.rate_e_refined >= c.rate_e);
    CHECK(c.rate_e == Approx(tight_rate_e).epsilon(1e-9));
  };
  GIVEN("the simulation gains (λ_q/2 binds)") {
    // Hand value: (1 − 0.3125/(λ_u k_q))/λmax(P_axis), λmax of [[1.3125, .125], [.125, .25]].
    const double lmax = (1.5625 + std::sqrt(1.5625 * 1.5625 - 4.0 * 0.3125)) / 2.0;
    check_rate(sim_gains(), (1.0 - 0.3125 / (0.3426 * 1.9684)) / lmax);
  }
  GIVEN("λ_q = 1 and λ_u = 0.2 (the e-term binds)") {
    KangGains g = sim_gains();
    g.lambda_q = 1.0;
    g.lambda_u = 0.2;
    const double lmax = (1.5625 + std::sqrt(1.5625 * 1.5625 - 4.0 * 0.3125)) / 2.0;
    const double rate_e = (1.0 - 0.3125 / (0.2 * 1.9684)) / lmax;
    const Certificate c = certify(g);
    CHECK(c.gamma == Approx(rate_e).epsilon(1e-9));
    check_rate(g, rate_e);
  }
}

SCENARIO("Q scaling (D15): P → sP, c → sc, ratio → ratio/s", "[verify][certificate]") {
  MatrixXd R = MatrixXd::Random(6, 6);
  const MatrixXd Q = R * R.transpose() + MatrixXd::Identity(6, 6);
  const Certificate base = certify(sim_gains(), Q);
  for (const double s : {0.1, 3.0, 10.0}) {
    const Certificate c = certify(sim_gains(), s * Q);
    CHECK((c.P - s * base.P).norm() < 1e-12 * s * base.P.norm());
    CHECK(c.c == Approx(s * base.c).epsilon(1e-12));
    CHECK(c.eta == Approx(s * base.eta).epsilon(1e-12));
    CHECK(c.gain_ratio == Approx(base.gain_ratio / s).epsilon(1e-12));
    CHECK(c.lambda_u_min == Approx(s * base.lambda_u_min).epsilon(1e-12));
  }
  KangGains g = sim_gains(true);  // fails at Q = I (ratio 0.38) …
  const Certificate small = certify(g, 0.3 * MatrixXd::Identity(9, 9));
  CHECK(small.gain_condition);  // … and holds at Q = 0.3 I: ratio 0.38/0.3 = 1.27 (D15)
  CHECK(small.gain_ratio == Approx(certify(g).gain_ratio / 0.3).epsilon(1e-12));
}

SCENARIO("The refined e-condition is implied by the paper's and equivalent for Q = I", "[verify][certificate]") {
  for (const double lu : {0.05, 0.15, 0.158, 0.16, 0.3, 1.0}) {
    KangGains g = sim_gains();
    g.lambda_u = lu;
    const Certificate c = certify(g);
    CHECK(c.refined_condition == c.gain_condition);
    CHECK(c.gain_condition == (lu > 0.3125 / 1.9684));
  }
  Lcg rnd{3};
  for (int k = 0; k < 200; ++k) {
    MatrixXd R(6, 6);
    for (int i = 0; i < 36; ++i) R(i / 6, i % 6) = rnd();
    KangGains g = sim_gains();
    g.lambda_u = 0.5 * (rnd() + 1.0);
    const Certificate c = certify(g, R * R.transpose() + 0.1 * MatrixXd::Identity(6, 6));
    if (c.gain_condition) CHECK(c.refined_condition);
    if (c.gain_condition) CHECK(c.rate_e_refined >= c.rate_e * (1.0 - 1e-12));
  }
}

SCENARIO("Non-Hurwitz or invalid gains are refused naming the field", "[verify][certificate]") {
  GIVEN("k_v ≤ 0 on axis 1") {
    KangGains g = sim_gains();
    g.K_v[1] = 0.0;
    CHECK(contains(gain_violations(g), "controller.K_v[1]: must be > 0 (got 0)"));
    CHECK_THROWS_AS(certify(g), std::invalid_argument);
    CHECK(message_contains(g, "controller.K_v[1]"));
  }
  GIVEN("k_i ≥ k_v k_x") {
    KangGains g = sim_gains(true);
    g.K_i[1] = 12.0;
    const auto v = gain_violations(g);
    REQUIRE(v.size() == 1);
    CHECK(v[0] == "controller.K_i[1]: must satisfy 0 < k_i < k_v*k_x = 10 (got 12)");
    CHECK(message_contains(g, "controller.K_i[1]: must satisfy 0 < k_i < k_v*k_x = 10 (got 12)"));
    g.K_i[1] = 10.0;  // marginal: A has a pair on the imaginary axis
    CHECK(contains(gain_violations(g), "controller.K_i[1]"));
    g.K_i[1] = 9.99;
    CHECK(gain_violations(g).empty());
    CHECK_NOTHROW(certify(g));
  }
  GIVEN("mixed K_i = [2, 0, 2]") {
    KangGains g = sim_gains(true);
    g.K_i[1] = 0.0;
    const auto v = gain_violations(g);
    REQUIRE(v.size() == 1);
    CHECK(v[0].rfind("controller.K_i[1]:", 0) == 0);
    CHECK(v[0].find("mixed") != std::string::npos);
    CHECK_THROWS_AS(certify(g), std::invalid_argument);
  }
  GIVEN("other fields") {
    KangGains g = sim_gains();
    g.k_q = -1;
    g.lambda_q = 0;
    g.lambda_u = -0.1;
    g.K_omega[2] = std::nan("");
    g.inertia[0] = 0;
    const auto v = gain_violations(g);
    CHECK(v.size() == 5);
    for (const char* k : {"controller.k_q", "controller.lambda_q", "controller.lambda_u", "controller.K_omega[2]",
                          "vehicle.inertia[0]"})
      CHECK(contains(v, k));
    g = sim_gains();
    g.lambda_u = 0.0;  // allowed (λ_u ≥ 0), but then the gain condition cannot hold
    const Certificate c = certify(g);
    CHECK_FALSE(c.gain_condition);
    CHECK(c.gamma == 0.0);
  }
  GIVEN("random gains") {
    THEN("gain_violations() is empty exactly when A is Hurwitz (checked by eigenvalues)") {
      Lcg rnd{7};
      int hurwitz = 0, not_hurwitz = 0;
      for (int k = 0; k < 500; ++k) {
        KangGains g = sim_gains(true);
        for (int a = 0; a < 3; ++a) {
          g.K_v[a] = 2.6 + 2.5 * rnd();  // mostly positive
          g.K_x[a] = (k % 10 == 0 ? -1.0 : 1.0) * (2.6 + 2.5 * rnd());
          g.K_i[a] = 5.0 + 6.0 * rnd();  // straddles 0 and k_v k_x
        }
        const double maxre = Eigen::EigenSolver<MatrixXd>(error_dynamics(g).A).eigenvalues().real().maxCoeff();
        if (std::abs(maxre) < 1e-9) continue;  // numerically marginal
        const bool ok = gain_violations(g).empty();
        CHECK(ok == (maxre < 0.0));
        (ok ? hurwitz : not_hurwitz)++;
      }
      CHECK(hurwitz > 20);
      CHECK(not_hurwitz > 20);
    }
  }
}

SCENARIO("Q must be a symmetric positive definite matrix of the right size", "[verify][certificate]") {
  const auto what = [](const MatrixXd& Q) -> std::string {
    try {
      certify(sim_gains(), Q);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return {};
  };
  CHECK(what(MatrixXd::Identity(9, 9)).find("6x6") != std::string::npos);
  MatrixXd Q = MatrixXd::Identity(6, 6);
  Q(0, 1) = 0.1;
  CHECK(what(Q).find("symmetric") != std::string::npos);
  Q = MatrixXd::Identity(6, 6);
  Q(4, 4) = -1e-3;
  CHECK(what(Q).find("positive definite") != std::string::npos);
  CHECK(what(MatrixXd::Identity(6, 6)).empty());
  CHECK(q_violation(MatrixXd::Identity(6, 6), 6).empty());
}

SCENARIO("Lyapunov solver on a non-symmetric, coupled A", "[verify][certificate]") {
  // A fully coupled Hurwitz matrix with a non-diagonal Q: the per-axis structure cannot hide a transpose error.
  MatrixXd A(3, 3);
  A << -1.0, 2.0, 0.5, -0.3, -2.0, 1.0, 0.1, -0.7, -1.5;
  MatrixXd Q(3, 3);
  Q << 2.0, 0.3, -0.1, 0.3, 1.0, 0.2, -0.1, 0.2, 1.5;
  const LyapunovSolution s = solve_lyapunov(A, Q);
  CHECK((A.transpose() * s.P + s.P * A + Q).norm() < 1e-13);
  CHECK((s.P - s.P.transpose()).norm() == 0.0);
  // P = ∫₀^∞ e^{Aᵀt} Q e^{At} dt, by the trapezoidal rule on a fine grid (independent definition).
  MatrixXd Pint = MatrixXd::Zero(3, 3);
  const double h = 1e-3;
  const MatrixXd Step = (A * h).exp();
  MatrixXd E = MatrixXd::Identity(3, 3);
  for (int k = 0; k <= 40000; ++k) {
    Pint += (k == 0 ? 0.5 : 1.0) * h * E.transpose() * Q * E;
    E = E * Step;
  }
  CHECK((Pint - s.P).norm() < 1e-6 * s.P.norm());
}

SCENARIO("ω̃(0) basin bounds of Theorem 2's proof", "[verify][certificate]") {
  const Certificate c = certify(sim_gains());
  // Hand values: λmax(I_f) = 0.0362; λmin(P) from the per-axis 2×2; ‖K‖ = sqrt(k_x² + k_v²) (K Kᵀ = K_x² + K_v²).
  const double lminP = (1.5625 - std::sqrt(1.5625 * 1.5625 - 4.0 * 0.3125)) / 2.0;
  const double Knorm = std::sqrt(16.0 + 6.25);
  const double g = 9.806;
  CHECK(c.K_norm == Approx(Knorm).epsilon(1e-12));
  CHECK(c.lambda_min_P == Approx(lminP).epsilon(1e-12));
  CHECK(c.omega_tilde_bound_qtilde0 == Approx(std::sqrt(4.0 * 1.9684 / 0.0362)).epsilon(1e-12));
  CHECK(c.omega_tilde_bound_qtilde0 == Approx(14.75).margin(5e-3));
  CHECK(c.omega_tilde_bound_ud_at_g == Approx(g / Knorm * std::sqrt(2.0 * lminP / 0.0362)).epsilon(1e-12));
  CHECK(c.omega_tilde_bound_ud_at_g == Approx(7.498).margin(5e-3));
  // The bound is the smaller one, and shrinks with the thresholds.
  CHECK(omega_tilde_bound(c, g, 0.0, 0.0) == Approx(c.omega_tilde_bound_ud_at_g));
  CHECK(omega_tilde_bound(c, g, 1.0, 0.5) == Approx((g - 1.0) / Knorm * std::sqrt(2.0 * lminP / 0.0362)));
  CHECK(omega_tilde_bound(c, 100.0, 0.0, 0.9) == Approx(std::sqrt(4.0 * 1.9684 * 0.1 / 0.0362)));
  CHECK(omega_tilde_bound(c, 1.0, 1.0, 0.0) == 0.0);   // u_min ≤ δ: nothing certified
  CHECK(omega_tilde_bound(c, g, 0.0, 1.0) == 0.0);     // q̃0 ≥ 1 only for ω̃(0) = 0
  CHECK_THROWS_AS(omega_tilde_bound(c, g, -1.0, 0.0), std::invalid_argument);
  CHECK_THROWS_AS(omega_tilde_bound(c, g, 0.0, 1.5), std::invalid_argument);
  THEN("at the q̃0 bound the worst V(0) equals 2k_q, the level at which q̃0 could reach 0") {
    const double w = c.omega_tilde_bound_qtilde0;
    CHECK(0.5 * 0.0362 * w * w == Approx(2.0 * 1.9684));
  }
  THEN("at the u_d bound the worst ‖e‖ reachable with V ≤ V(0) makes ‖K e‖ = g") {
    const double w = c.omega_tilde_bound_ud_at_g, V0 = 0.5 * 0.0362 * w * w;
    CHECK(Knorm * std::sqrt(V0 / lminP) == Approx(g));
  }
  CHECK(omega_tilde_bound(certify(sim_gains(true)), g, 0.0, 0.0) == 0.0);  // gain condition fails
}

SCENARIO("JSON report", "[verify][certificate]") {
  const nlohmann::json v = to_json(certify(sim_gains()));
  CHECK(v["mode"] == "velocity");
  CHECK(v["A_dims"] == nlohmann::json({6, 6}));
  CHECK(v["B_dims"] == nlohmann::json({6, 3}));
  REQUIRE(v["P"].size() == 6);
  CHECK(v["P"][0].size() == 6);
  CHECK(v["P"][0][0].get<double>() == Approx(1.3125));
  CHECK(v["P"][3][0].get<double>() == Approx(0.125));
  CHECK(v["gain_condition"]["holds"] == true);
  CHECK(v["gamma"].get<double>() == Approx(0.0625));
  CHECK(v["theorem1"]["alpha_corrected"].get<double>() == Approx(0.0625));
  CHECK(v["omega_tilde_bound_qtilde0"].is_number());
  const nlohmann::json p = to_json(certify(sim_gains(true)));
  CHECK(p["mode"] == "position");
  CHECK(p["A_dims"] == nlohmann::json({9, 9}));
  CHECK(p["gain_condition"]["holds"] == false);
  CHECK(p["gamma"].is_null());
  CHECK(p["omega_tilde_bound_ud_at_g"].is_null());
  CHECK(p["gain_condition"]["lambda_u_min"].get<double>() == Approx(0.899).margin(5e-4));
}
