// The attitude references alone (control/kang/attitude_reference.hpp; SPEC §4 steps 6–8, §5): modes E and
// T (q_d, s, ṡ; mode T's three k = 0 formulas and the transport), the shared steps 6–8 (Ω_d, Ω̇_d, the sign
// rule, ω_d, ω̇_d, ω̃) and mode P's reduced error. Checked against hand-computed cases, the defining
// properties (R(q_d) e_z = n, the heading of q_d), and central differences along closed-form paths:
// n(t) on the sphere at constant polar and azimuth rates (ṅ, n̈ by the chain rule, written here),
// ψ_d(t) a quadratic, the measured q(t) = q(0) ⊗ q_axis(ω̂, |ω| t) at a constant body rate ω.
//
// Tolerances: central differences with d = 1e-5 s of signals with O(1–10) third derivatives err by
// ≈ d²|f'''|/6 ≲ 2e-10 plus rounding ≈ 1e-16/d = 1e-11; the checks use 1e-7 relative, far below the O(1)
// change of a wrong sign or factor (every term is made O(1) here). Algebraic identities use 1e-14.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <stdexcept>

#include "quadsim/control/kang/attitude_reference.hpp"
#include "quadsim/math/quaternion.hpp"

using namespace quadsim;
using namespace quadsim::control::kang;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;
using math::Quat;

namespace {

constexpr double kD = 1e-5;  // central-difference step [s]

Quat neg(const Quat& q) { return math::quat(-q.w(), -q.x(), -q.y(), -q.z()); }
Vector4d wxyz(const Quat& q) { return math::to_wxyz(q); }
double rel(const Vector3d& a, const Vector3d& b) { return (a - b).norm() / std::max(1e-3, b.norm()); }

/// Central difference of a quaternion signal q(t) at t, as a quaternion (not unit).
Quat quat_rate(const std::function<Quat(double)>& q, double t) {
  const Vector4d d = (wxyz(q(t + kD)) - wxyz(q(t - kD))) / (2 * kD);
  return math::quat(d[0], d[1], d[2], d[3]);
}
/// Inertial angular velocity Ω of q(t): q̇ = ½ [0; Ω] ⊗ q  ⇒  Ω = 2 vec(q̇ ⊗ q*).
Vector3d inertial_rate(const std::function<Quat(double)>& q, double t) { return 2.0 * (quat_rate(q, t) * q(t).conjugate()).vec(); }
/// Body angular velocity ω of q(t): q̇ = ½ q ⊗ [0; ω]  ⇒  ω = 2 vec(q* ⊗ q̇).
Vector3d body_rate(const std::function<Quat(double)>& q, double t) { return 2.0 * (q(t).conjugate() * quat_rate(q, t)).vec(); }
Vector3d vec_rate(const std::function<Vector3d(double)>& v, double t) { return (v(t + kD) - v(t - kD)) / (2 * kD); }
double scalar_rate(const std::function<double(double)>& f, double t) { return (f(t + kD) - f(t - kD)) / (2 * kD); }

/// n(t) = (sin θ cos φ, sin θ sin φ, cos θ), θ = θ0 + θ1 t, φ = φ0 + φ1 t. With the spherical frame
/// (e_r = n, e_θ, e_φ): ṅ = θ1 e_θ + φ1 sin θ e_φ,
/// n̈ = −(θ1² + φ1² sin²θ) e_r − φ1² sin θ cos θ e_θ + 2 θ1 φ1 cos θ e_φ (θ̈ = φ̈ = 0).
struct ThrustPath {
  double th0 = 0.9, th1 = 0.7, ph0 = 0.4, ph1 = -1.1;
  ThrustDirection at(double t) const {
    const double th = th0 + th1 * t, ph = ph0 + ph1 * t;
    const double st = std::sin(th), ct = std::cos(th), sp = std::sin(ph), cp = std::cos(ph);
    const Vector3d er(st * cp, st * sp, ct), eth(ct * cp, ct * sp, -st), eph(-sp, cp, 0.0);
    ThrustDirection d;
    d.n = er;
    d.n_dot = th1 * eth + ph1 * st * eph;
    d.n_ddot = -(th1 * th1 + ph1 * ph1 * st * st) * er - ph1 * ph1 * st * ct * eth + 2 * th1 * ph1 * ct * eph;
    d.h = d.n.x() * d.n_dot.y() - d.n.y() * d.n_dot.x();
    d.h_dot = d.n.x() * d.n_ddot.y() - d.n.y() * d.n_ddot.x();
    return d;
  }
};

/// ψ_d(t) = 0.5 + 0.4 t + 0.3 t².
DesiredHeading heading_at(double t) { return {0.5 + 0.4 * t + 0.3 * t * t, 0.4 + 0.6 * t, 0.6}; }

/// The measured attitude at a constant body rate: q(t) = q(0) ⊗ q_axis(ω̂, |ω| t).
struct BodyPath {
  Quat q0 = math::q_axis(Vector3d(-0.4, 0.7, 0.2).normalized(), 2.3);
  Vector3d w{0.8, -0.5, 1.2};
  Quat at(double t) const { return q0 * math::q_axis(w.normalized(), w.norm() * t); }
};

AttitudeError error_at(const DesiredAttitude& a, const ThrustDirection& d, const Quat& q, const Vector3d& w) {
  return attitude_error(a, d, q, math::rotation(q), w);
}

}  // namespace

SCENARIO("Attitude reference tests: the closed-form paths are what they claim", "[control][kang][attitude_reference]") {
  const ThrustPath path;
  const double t = 0.3;
  const ThrustDirection d = path.at(t);
  CHECK(std::abs(d.n.norm() - 1.0) < 1e-14);
  CHECK(rel(d.n_dot, vec_rate([&](double s) { return path.at(s).n; }, t)) < 1e-7);
  CHECK(rel(d.n_ddot, vec_rate([&](double s) { return path.at(s).n_dot; }, t)) < 1e-7);
  CHECK(d.h_dot == Approx(scalar_rate([&](double s) { return path.at(s).h; }, t)).epsilon(1e-7));
  CHECK(d.n_ddot.norm() > 0.5);
  const BodyPath body;
  CHECK(rel(body_rate([&](double s) { return body.at(s); }, t), body.w) < 1e-7);
}

SCENARIO("Mode E: q_d = p_min(n) ⊗ q_z(ψ_d) and its twist rate", "[control][kang][attitude_reference][explicit]") {
  GIVEN("hand-computed cases") {
    WHEN("n = e_z") {
      ThrustDirection d;
      d.n_dot = Vector3d(0.3, -0.2, 0.0);  // h = n_x ṅ_y − n_y ṅ_x = 0 (the default)
      const DesiredAttitude a = explicit_attitude(d, {0.8, 0.5, -0.1});
      THEN("q_d = q_z(ψ_d) = (cos 0.4, 0, 0, sin 0.4), s = ψ̇_d") {
        CHECK((wxyz(a.q_d) - Vector4d(std::cos(0.4), 0, 0, std::sin(0.4))).norm() < 1e-14);
        CHECK(a.s == 0.5);
      }
    }
    WHEN("n = e_x, ψ_d = 0") {
      ThrustDirection d;
      d.n = Vector3d::UnitX();
      const DesiredAttitude a = explicit_attitude(d, {});
      THEN("q_d = q_y(π/2) = (√½, 0, √½, 0)") {
        CHECK((wxyz(a.q_d) - Vector4d(std::sqrt(0.5), 0, std::sqrt(0.5), 0)).norm() < 1e-14);
      }
    }
    WHEN("n = −e_z exactly (documented singularity)") {
      ThrustDirection d;
      d.n = -Vector3d::UnitZ();
      const DesiredAttitude a = explicit_attitude(d, {});
      THEN("the result is not finite") { CHECK_FALSE(std::isfinite(a.q_d.w())); }
    }
  }
  GIVEN("the closed-form paths n(t), ψ_d(t)") {
    const ThrustPath path;
    const double t = 0.3;
    const auto qd = [&](double s) { return explicit_attitude(path.at(s), heading_at(s)).q_d; };
    const ThrustDirection d = path.at(t);
    const DesiredAttitude a = explicit_attitude(d, heading_at(t));
    THEN("R(q_d) e_z = n and heading(q_d) = ψ_d") {
      CHECK((math::body_z(a.q_d) - d.n).norm() < 1e-14);
      CHECK(std::abs(math::wrap(math::heading(a.q_d) - heading_at(t).psi)) < 1e-14);
    }
    THEN("s is the twist of q_d about n: s = n·Ω with Ω = 2 vec(q̇_d ⊗ q_d*) by central differences") {
      const Vector3d Omega = inertial_rate(qd, t);
      REQUIRE(std::abs(a.s) > 0.1);
      CHECK(a.s == Approx(d.n.dot(Omega)).epsilon(1e-7));
      // and the remaining part is n × ṅ: q_d's z axis follows n without any other spin
      CHECK(rel(Vector3d(Omega - d.n.dot(Omega) * d.n), d.n.cross(d.n_dot)) < 1e-7);
    }
    THEN("ṡ is the derivative of s") {
      const double fd = scalar_rate([&](double s) { return explicit_attitude(path.at(s), heading_at(s)).s; }, t);
      REQUIRE(std::abs(a.s_dot) > 0.1);
      CHECK(a.s_dot == Approx(fd).epsilon(1e-7));
    }
  }
}

SCENARIO("Mode T at k = 0: the three formulas", "[control][kang][attitude_reference][transport]") {
  const TransportReference ref({2.0, 1.0 / 400.0});
  GIVEN("a thrust direction away from −e_z") {
    const Vector3d n = Vector3d(0.3, -0.4, 0.8).normalized();
    const Quat q = math::q_axis(Vector3d(1, 2, 3).normalized(), 2.0);
    const TransportInitial a = ref.initial(n, 0.7, q), b = ref.initial(n, 0.7, neg(q));
    THEN("the generic formula p_min(n) ⊗ q_z(ψ_d), independent of the measured attitude") {
      REQUIRE(a.start == TransportStart::Generic);
      CHECK((wxyz(a.q_d) - wxyz(math::p_min(n) * math::q_z(0.7))).norm() < 1e-14);
      CHECK(wxyz(a.q_d) == wxyz(b.q_d));
      CHECK((math::body_z(a.q_d) - n).norm() < 1e-14);
      CHECK(std::abs(math::wrap(math::heading(a.q_d) - 0.7)) < 1e-14);
    }
  }
  GIVEN("n = −e_z and a vehicle rolled 90° about x with heading 0.7: q = q_z(0.7) ⊗ q_x(π/2)") {
    const Vector3d n(0, 0, -1);
    const Quat q = math::q_z(0.7) * math::q_axis(Vector3d::UnitX(), math::kPi / 2);
    const TransportInitial a = ref.initial(n, 0.0, q), b = ref.initial(n, 0.0, neg(q));
    THEN("q_d = p_between(b3, n) ⊗ q = q_z(0.7) ⊗ q_x(π) = (0, cos 0.35, sin 0.35, 0), and −q gives −q_d") {
      // b3 = (sin 0.7, −cos 0.7, 0) ⊥ n: the 90° turn about b3 × n = (cos 0.7, sin 0.7, 0), i.e.
      // q_z(0.7) q_x(π/2) q_z(−0.7), times q.
      REQUIRE(a.start == TransportStart::TurnOntoThrust);
      REQUIRE(b.start == TransportStart::TurnOntoThrust);
      const Vector4d expected(0.0, std::cos(0.35), std::sin(0.35), 0.0);
      CHECK((wxyz(a.q_d) - expected).norm() < 1e-14);
      CHECK((wxyz(b.q_d) + expected).norm() < 1e-14);
      CHECK((math::body_z(a.q_d) - n).norm() < 1e-14);
    }
  }
  GIVEN("n = −e_z and an upright vehicle with heading 0.7: q = q_z(0.7), b3 = −n") {
    const Vector3d n(0, 0, -1);
    const Quat q = math::q_z(0.7);
    const TransportInitial a = ref.initial(n, 0.0, q), b = ref.initial(n, 0.0, neg(q));
    THEN("q_d = q ⊗ q_x(π) = (c, 0, 0, s) ⊗ (0, 1, 0, 0) = (0, cos 0.35, sin 0.35, 0), and −q gives −q_d") {
      REQUIRE(a.start == TransportStart::HalfTurn);
      REQUIRE(b.start == TransportStart::HalfTurn);
      const Vector4d expected(0.0, std::cos(0.35), std::sin(0.35), 0.0);
      CHECK((wxyz(a.q_d) - expected).norm() < 1e-14);
      CHECK((wxyz(b.q_d) + expected).norm() < 1e-14);
      CHECK((math::body_z(a.q_d) - n).norm() < 1e-14);
    }
  }
}

SCENARIO("Mode T for k ≥ 1: the transport step", "[control][kang][attitude_reference][transport]") {
  const double T = 1.0 / 400.0;
  const TransportReference ref({2.0, T});
  GIVEN("n⁻ = e_z, n = e_x, s⁻ = 0, q_d⁻ = 1") {
    const Quat q = ref.transport(Vector3d::UnitX(), Vector3d::UnitZ(), 0.0, Quat::Identity());
    THEN("q_d = p_between(e_z, e_x) = q_y(π/2) = (√½, 0, √½, 0)") {
      CHECK((wxyz(q) - Vector4d(std::sqrt(0.5), 0, std::sqrt(0.5), 0)).norm() < 1e-14);
    }
  }
  GIVEN("n = n⁻ = e_z, s⁻ = 40 rad/s, q_d⁻ = q_z(0.3)") {
    const Quat q = ref.transport(Vector3d::UnitZ(), Vector3d::UnitZ(), 40.0, math::q_z(0.3));
    THEN("q_d = q_z(T s⁻) ⊗ q_d⁻ = q_z(0.4)") { CHECK((wxyz(q) - wxyz(math::q_z(0.4))).norm() < 1e-14); }
  }
  GIVEN("a generic step along the thrust path, from q_d⁻ = p_min(n⁻) ⊗ q_z(1.3) and from −q_d⁻") {
    const ThrustPath path;
    const Vector3d n_prev = path.at(0.3).n, n = path.at(0.3 + T).n;
    const Quat qp = math::p_min(n_prev) * math::q_z(1.3);
    const Quat a = ref.transport(n, n_prev, 0.9, qp), b = ref.transport(n, n_prev, 0.9, neg(qp));
    THEN("R(q_d) e_z = n, q_d is unit, and −q_d⁻ gives −q_d (q_d is stored before the sign rule)") {
      CHECK((math::body_z(a) - n).norm() < 1e-14);
      CHECK(std::abs(a.norm() - 1.0) < 1e-14);
      CHECK((wxyz(a) + wxyz(b)).norm() < 1e-14);
    }
    THEN("the step turns q_d about n by T s⁻ beyond the minimal rotation: q_d ⊗ q_d,0* = q_axis(n, T s⁻)") {
      const Quat q0 = ref.transport(n, n_prev, 0.0, qp);
      CHECK((wxyz(a * q0.conjugate()) - wxyz(math::q_axis(n, T * 0.9))).norm() < 1e-14);
    }
  }
}

SCENARIO("Mode T: the heading feedback s, ṡ (D10)", "[control][kang][attitude_reference][transport]") {
  const double k = 2.0;
  const TransportReference ref({k, 1.0 / 400.0});
  GIVEN("n = e_z at rest (w_ψ = 1, h = 0) and q_d = q_z(ψ_d − e) with heading error e = 0.3") {
    const ThrustDirection d;  // n = e_z, ṅ = n̈ = 0
    const DesiredHeading hd{0.8, 0.5, -0.1};
    const Quat qd = math::q_z(0.8 - 0.3);
    const DesiredAttitude a = ref.twist(qd, d, hd);
    THEN("s = ψ̇_d + k sin e and ṡ = ψ̈_d + k cos e (ψ̇_d − s) = ψ̈_d − k² sin e cos e") {
      CHECK(a.s == Approx(0.5 + k * std::sin(0.3)).epsilon(1e-14));
      CHECK(a.s_dot == Approx(-0.1 - k * k * std::sin(0.3) * std::cos(0.3)).epsilon(1e-14));
      CHECK(wxyz(a.q_d) == wxyz(qd));  // q_d passes through
    }
    THEN("−q_d gives the same s and ṡ") {
      const DesiredAttitude b = ref.twist(neg(qd), d, hd);
      CHECK(b.s == Approx(a.s).epsilon(1e-14));
      CHECK(b.s_dot == Approx(a.s_dot).epsilon(1e-14));
    }
    THEN("s is continuous where e wraps past ±π (e = π ∓ 0.05): s = ψ̇_d ± k sin 0.05") {
      const double s_lo = ref.twist(math::q_z(0.8 - (math::kPi - 0.05)), d, hd).s;
      const double s_hi = ref.twist(math::q_z(0.8 - (math::kPi + 0.05)), d, hd).s;
      CHECK(s_lo == Approx(0.5 + k * std::sin(0.05)).epsilon(1e-12));
      CHECK(s_hi == Approx(0.5 - k * std::sin(0.05)).epsilon(1e-12));
    }
    THEN("with k_ψ = 0, s = ψ̇_d and ṡ = ψ̈_d") {
      const DesiredAttitude z = TransportReference({0.0, 1.0 / 400.0}).twist(math::q_z(0.5), d, hd);
      CHECK(z.s == 0.5);
      CHECK(z.s_dot == -0.1);
    }
  }
  GIVEN("q_d moving as its own Ω_d says, q̇_d = ½ [0; n × ṅ + s n] ⊗ q_d, along the paths n(t), ψ_d(t)") {
    const ThrustPath path;
    const double t0 = 0.3;
    // q_d(t0) with R e_z = n(t0) and a heading error of 1 rad; RK4 in steps of 1e-7 s to t0 ± kD.
    const auto rhs = [&](double t, const Vector4d& qv) {
      const Quat q = math::quat(qv[0], qv[1], qv[2], qv[3]);
      const ThrustDirection d = path.at(t);
      const double s = ref.twist(q, d, heading_at(t)).s;
      return wxyz(math::pure(0.5 * (d.n.cross(d.n_dot) + s * d.n)) * q);
    };
    const auto flow = [&](Vector4d q, double span) {
      const int steps = 100;
      const double h = span / steps;
      double t = t0;
      for (int i = 0; i < steps; ++i, t += h) {
        const Vector4d k1 = rhs(t, q), k2 = rhs(t + h / 2, q + h / 2 * k1), k3 = rhs(t + h / 2, q + h / 2 * k2),
                       k4 = rhs(t + h, q + h * k3);
        q += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      }
      return math::quat(q[0], q[1], q[2], q[3]);
    };
    const Quat q_mid = math::p_min(path.at(t0).n) * math::q_z(heading_at(t0).psi - 1.0);
    const Quat q_plus = flow(wxyz(q_mid), kD), q_minus = flow(wxyz(q_mid), -kD);
    const DesiredAttitude a = ref.twist(q_mid, path.at(t0), heading_at(t0));
    const DesiredAttitude ap = ref.twist(q_plus, path.at(t0 + kD), heading_at(t0 + kD));
    const DesiredAttitude am = ref.twist(q_minus, path.at(t0 - kD), heading_at(t0 - kD));
    THEN("its z axis stays on n") {
      CHECK((math::body_z(q_plus) - path.at(t0 + kD).n).norm() < 1e-12);
      CHECK((math::body_z(q_minus) - path.at(t0 - kD).n).norm() < 1e-12);
    }
    THEN("ṡ is the derivative of s along that motion") {
      REQUIRE(std::abs(a.s_dot) > 0.1);
      CHECK(a.s_dot == Approx((ap.s - am.s) / (2 * kD)).epsilon(1e-7));
    }
    THEN("the heading rate of q_d is s + h/(1 + n_z) (SPEC step 6)") {
      const double fd = math::wrap(math::heading(q_plus) - math::heading(q_minus)) / (2 * kD);
      const ThrustDirection d = path.at(t0);
      CHECK(fd == Approx(a.s + d.h / (1.0 + d.n.z())).epsilon(1e-7));
    }
  }
}

SCENARIO("Steps 6–8: Ω_d, the sign rule, ω_d and ω̃", "[control][kang][attitude_reference]") {
  GIVEN("q = q_d ⊗ q_axis(a, θ): a body-frame error of θ about a") {
    const ThrustPath path;
    const ThrustDirection d = path.at(0.3);
    const DesiredAttitude des = explicit_attitude(d, heading_at(0.3));
    const Vector3d axis = Vector3d(0.2, -0.9, 0.4).normalized(), w(0.8, -0.5, 1.2);
    WHEN("θ = 0.8 rad < π") {
      const AttitudeError e = error_at(des, d, des.q_d * math::q_axis(axis, 0.8), w);
      THEN("q̃ = q_axis(a, 0.8), not flipped") {
        CHECK_FALSE(e.flipped);
        CHECK((wxyz(e.q_tilde) - wxyz(math::q_axis(axis, 0.8))).norm() < 1e-14);
      }
    }
    WHEN("θ = 5 rad > π") {
      const AttitudeError e = error_at(des, d, des.q_d * math::q_axis(axis, 5.0), w);
      THEN("the sign rule flips q̃ to the shorter rotation q_axis(−a, 2π − 5)") {
        REQUIRE(e.flipped);
        CHECK(e.q_tilde.w() > 0.0);
        CHECK((wxyz(e.q_tilde) - wxyz(math::q_axis(-axis, 2 * math::kPi - 5.0))).norm() < 1e-14);
      }
    }
    WHEN("the measured attitude is given as q and as −q") {
      const Quat q = des.q_d * math::q_axis(axis, 2.0);
      const AttitudeError a = error_at(des, d, q, w), b = error_at(des, d, neg(q), w);
      THEN("q̃ and every rate are the same; exactly one of the two was flipped") {
        CHECK(a.flipped != b.flipped);
        CHECK(wxyz(a.q_tilde) == wxyz(b.q_tilde));
        CHECK(a.w_d_B == b.w_d_B);
        CHECK(a.w_d_dot_B == b.w_d_dot_B);
        CHECK(a.w_tilde_B == b.w_tilde_B);
      }
    }
  }
  GIVEN("mode E's q_d(t) along the paths and the measured q(t) at a constant body rate") {
    const ThrustPath path;
    const BodyPath body;
    const double t = 0.3;
    const auto des = [&](double s) { return explicit_attitude(path.at(s), heading_at(s)); };
    const auto err = [&](double s) { return error_at(des(s), path.at(s), body.at(s), body.w); };
    const AttitudeError e = err(t);
    THEN("Ω_d = n × ṅ + s n is the angular velocity of q_d, and Ω̇_d its derivative") {
      CHECK(rel(e.Omega_d_W, inertial_rate([&](double s) { return des(s).q_d; }, t)) < 1e-7);
      REQUIRE(e.Omega_d_dot_W.norm() > 0.5);
      CHECK(rel(e.Omega_d_dot_W, vec_rate([&](double s) { return err(s).Omega_d_W; }, t)) < 1e-7);
    }
    THEN("ω_d = Rᵀ Ω_d in the measured body axes, and ω̇_d (13) its derivative") {
      CHECK(rel(e.w_d_B, Vector3d(math::rotation(body.at(t)).transpose() * e.Omega_d_W)) < 1e-14);
      REQUIRE(e.w_d_dot_B.norm() > 0.5);
      CHECK(rel(e.w_d_dot_B, vec_rate([&](double s) { return err(s).w_d_B; }, t)) < 1e-7);
    }
    THEN("ω̃ = ω − ω_d drives the error: q̃̇ = ½ q̃ ⊗ [0; ω̃] (D5)") {
      REQUIRE(err(t - kD).flipped == err(t + kD).flipped);  // no sign-rule jump inside the difference
      CHECK(rel(e.w_tilde_B, body_rate([&](double s) { return err(s).q_tilde; }, t)) < 1e-7);
      CHECK(rel(e.w_tilde_B, Vector3d(body.w - e.w_d_B)) < 1e-14);
    }
  }
}

SCENARIO("Mode P: the paper-literal reduced error (31)–(33) [D9]", "[control][kang][attitude_reference][paper]") {
  GIVEN("a level vehicle and n = (sin 0.6, 0, cos 0.6), at rest") {
    const Vector3d n(std::sin(0.6), 0.0, std::cos(0.6));
    const PaperAttitudeError e = paper_attitude_error(n, Vector3d::Zero(), Quat::Identity(), Matrix3d::Identity(),
                                                      Vector3d::Zero());
    THEN("û = n, q̃ = p_min(n)* = (cos 0.3, 0, −sin 0.3, 0), q_d = q_y(0.6), ω̃ = 0") {
      CHECK((e.u_hat_B - n).norm() < 1e-14);
      CHECK((wxyz(e.q_tilde) - Vector4d(std::cos(0.3), 0.0, -std::sin(0.3), 0.0)).norm() < 1e-14);
      CHECK((wxyz(e.q_d) - Vector4d(std::cos(0.3), 0.0, std::sin(0.3), 0.0)).norm() < 1e-14);
      CHECK(e.w_tilde_B.norm() == 0.0);
    }
  }
  GIVEN("the thrust path and the measured q(t) at a constant body rate") {
    const ThrustPath path;
    const BodyPath body;
    const double t = 0.3;
    const auto err = [&](double s) {
      const ThrustDirection d = path.at(s);
      const Quat q = body.at(s);
      return paper_attitude_error(d.n, d.n_dot, q, math::rotation(q), body.w);
    };
    const PaperAttitudeError e = err(t);
    REQUIRE(e.u_hat_B.z() > -0.9);  // away from the singularity û = −e_z
    THEN("q̃ has no yaw part (q̃3 = 0, q̃0 ≥ 0) and q_d = q ⊗ q̃* has R(q_d) e_z = n") {
      CHECK(e.q_tilde.z() == 0.0);
      CHECK(e.q_tilde.w() >= 0.0);
      CHECK((math::body_z(e.q_d) - path.at(t).n).norm() < 1e-14);
    }
    THEN("û̇ = Rᵀ ṅ − ω × û is the derivative of û = Rᵀ n ((33) corrected)") {
      REQUIRE(e.u_hat_dot_B.norm() > 0.5);
      CHECK(rel(e.u_hat_dot_B, vec_rate([&](double s) { return err(s).u_hat_B; }, t)) < 1e-7);
    }
    THEN("ω̃ obeys q̃̇ = ½ q̃ ⊗ [0; ω̃], and ω_d = ω − ω̃ is q_d's angular velocity in the measured body axes") {
      REQUIRE(e.w_tilde_B.norm() > 0.5);
      CHECK(rel(e.w_tilde_B, body_rate([&](double s) { return err(s).q_tilde; }, t)) < 1e-7);
      const Vector3d Omega_d = inertial_rate([&](double s) { return err(s).q_d; }, t);
      CHECK(rel(e.w_d_B, Vector3d(math::rotation(body.at(t)).transpose() * Omega_d)) < 1e-7);
    }
    THEN("−q gives the same û, q̃, ω̃ and ω_d, and −q_d") {
      const ThrustDirection d = path.at(t);
      const Quat q = body.at(t);
      const PaperAttitudeError m = paper_attitude_error(d.n, d.n_dot, neg(q), math::rotation(neg(q)), body.w);
      CHECK(wxyz(m.q_tilde) == wxyz(e.q_tilde));
      CHECK(m.w_tilde_B == e.w_tilde_B);
      CHECK(m.w_d_B == e.w_d_B);
      CHECK((wxyz(m.q_d) + wxyz(e.q_d)).norm() < 1e-14);
    }
  }
}

SCENARIO("Mode T parameters are validated", "[control][kang][attitude_reference][transport]") {
  CHECK_NOTHROW(TransportReference({0.0, 0.0025}));
  CHECK_THROWS_AS(TransportReference({-1.0, 0.0025}), std::invalid_argument);
  CHECK_THROWS_AS(TransportReference({2.0, 0.0}), std::invalid_argument);
  CHECK_THROWS_AS(TransportReference({std::nan(""), 0.0025}), std::invalid_argument);
}
