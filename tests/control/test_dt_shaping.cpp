// Tests for DT trajectory shaping, SPEC.md §3 (D13): initial conditions checked against the vehicle's
// own kinematics (finite differences of q(t) = q0 ⊗ exp(ω0 t/2)) and the controller's §4 formulas,
// derivatives against central finite differences, and the minimum-thrust bound against a grid search.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "../support/fd_check.hpp"
#include "quadsim/control/dt_shaping.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/math/quaternion.hpp"

using namespace quadsim::control;
using namespace quadsim::math;

namespace {

constexpr double kG = 9.806;

Quat random_unit(unsigned seed) {
  std::srand(seed);
  Vector4d v = Vector4d::Random();
  v.normalize();
  return quat(v[0], v[1], v[2], v[3]);
}

Quat negated(const Quat& q) { return quat(-q.w(), -q.x(), -q.y(), -q.z()); }

// Attitude after rotating at constant body rate ω for t seconds: q0 ⊗ q_axis(ω̂, |ω| t).
Quat rotated(const Quat& q0, const Vector3d& w_B, double t) {
  return q0 * q_axis(w_B.normalized(), w_B.norm() * t);
}

// A non-trivial reference with ψ̈_r ≠ 0 (so D2 of the yaw blend is exercised): sine-velocity position,
// heading ψ_r = 2.9 + 0.5 sin(1.3 t + 0.6).
struct TestReference {
  Reference position{SineVelocityReference{Vector3d(0.2, -0.4, 1.0), Vector3d(0.8, -0.5, 0.3), 0.35, 0.4}};
  DesiredSignals operator()(double t) const {
    DesiredSignals d = position.evaluate(t);
    d.psi = 2.9 + 0.5 * std::sin(1.3 * t + 0.6);
    d.psi_dot = 0.65 * std::cos(1.3 * t + 0.6);
    d.psi_ddot = -0.845 * std::sin(1.3 * t + 0.6);
    return d;
  }
};

struct Start {
  Quat q0;
  Vector3d x0, v0, w0;
};

Start random_start(unsigned seed) {
  Start s;
  s.q0 = random_unit(seed);
  s.x0 = Vector3d::Random();
  s.v0 = 2.0 * Vector3d::Random();
  s.w0 = 3.0 * Vector3d::Random();
  return s;
}

}  // namespace

TEST_CASE("DT at t = 0 matches the initial state", "[control][dt]") {
  const TestReference ref;
  const DesiredSignals r0 = ref(0.0);
  int checked_modeE_fd = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const Start st = random_start(seed);
    const Matrix3d R0 = rotation(st.q0);
    const Vector3d n0 = R0.col(2), W0 = R0 * st.w0;
    for (double s0_param : {0.0, 7.5}) {
      const double s0 = s0_param > 0 ? s0_param : kG;  // 0 means g
      for (bool rate_matched : {false, true}) {
        for (bool explicit_mode : {false, true}) {
          const DtShaping dt = DtShaping::build({true, 2.0, s0_param, rate_matched}, r0, st.x0, st.v0, st.q0,
                                                st.w0, kG, explicit_mode);
          const DesiredSignals d = dt.apply(r0, 0.0);
          INFO("seed " << seed << " s0 " << s0 << " rate_matched " << rate_matched << " E " << explicit_mode);
          CHECK((d.x - st.x0).norm() < 1e-13);
          CHECK((d.v - st.v0).norm() < 1e-13);
          // u_d(0) = a_d(0) + g e_z = s0 R(q0) e_z.
          CHECK((d.a + kG * e_z() - s0 * R0.col(2)).norm() < 1e-12);
          // u̇_d(0) = j*: 0, or (rate-matched) d/dt of the thrust s0 b3 while rotating at ω0.
          const double h = 1e-6;
          const Vector3d b3_dot =
              (body_z(rotated(st.q0, st.w0, h)) - body_z(rotated(st.q0, st.w0, -h))) / (2 * h);
          const Vector3d j_star = rate_matched ? Vector3d(s0 * b3_dot) : Vector3d::Zero();
          CHECK((d.j - j_star).norm() < 1e-7 * (1 + j_star.norm()));
          // ψ_d(0) ≡ heading(q0) mod 2π; ψ̈_d(0) = 0.
          CHECK(std::abs(std::remainder(d.psi - heading(st.q0), 2 * kPi)) < 1e-12);
          CHECK(std::abs(d.psi_ddot) < 1e-12);

          // Controller at t = 0 with e = 0 (SPEC §4 steps 3–6): Ω_d(0) = Ω0 if rate-matched, else 0.
          const Vector3d u = d.a + kG * e_z();
          const double nu = u.norm();
          const Vector3d n = u / nu;
          const Vector3d n_dot = (d.j - n.dot(d.j) * n) / nu;
          const double hh = n.x() * n_dot.y() - n.y() * n_dot.x();
          const double s = explicit_mode ? d.psi_dot - hh / (1 + n.z()) : d.psi_dot;  // e_ψ(0) = 0 in mode T
          const Vector3d Omega_d = n.cross(n_dot) + s * n;
          const Vector3d Omega_expected = rate_matched ? W0 : Vector3d::Zero();
          CHECK((Omega_d - Omega_expected).norm() < 1e-9 * (1 + W0.norm()) / std::max(1 + n.z(), 1e-3));

          if (!rate_matched) CHECK(d.psi_dot == Approx(0.0).margin(1e-13));
          // Mode E, rate-matched: ψ̇_d(0) is the heading rate of the rotating vehicle itself
          // (FD away from the n_z = −1 singularity).
          if (rate_matched && explicit_mode && n0.z() > -0.8) {
            const double dh = std::remainder(
                heading(rotated(st.q0, st.w0, h)) - heading(rotated(st.q0, st.w0, -h)), 2 * kPi);
            CHECK(d.psi_dot == Approx(dh / (2 * h)).epsilon(1e-7).margin(1e-7));
            ++checked_modeE_fd;
          }
          if (rate_matched && !explicit_mode) CHECK(d.psi_dot == Approx(n0.dot(W0)).margin(1e-12));
        }
      }
    }
  }
  CHECK(checked_modeE_fd >= 10);
}

TEST_CASE("DT blend decays and its derivatives are consistent", "[control][dt]") {
  const TestReference ref;
  const Start st = random_start(7);
  for (bool rate_matched : {false, true}) {
    const DtShaping dt =
        DtShaping::build({true, 2.0, 0.0, rate_matched}, ref(0.0), st.x0, st.v0, st.q0, st.w0, kG, true);
    auto xd = [&](double t) { return dt.apply(ref(t), t); };
    auto blend = [&](double t) { return dt.blend(t); };

    SECTION(rate_matched ? "rate-matched: finite differences" : "j* = 0: finite differences") {
      // t = 0 is included: the blend is polynomial × exponential, smooth through 0.
      for (double t : {0.0, 0.13, 0.5, 1.1, 2.7, 6.0}) {
        quadsim::testing::check_derivatives(blend, t, 1.0, 0.5);
        quadsim::testing::check_derivatives(xd, t, 1.0, 0.5);
      }
      // Yaw D3 = 0: δ_ψ'''(0) = 0.
      const double h = 1e-5;
      CHECK(std::abs((dt.blend(h).psi_ddot - dt.blend(-h).psi_ddot) / (2 * h)) < 1e-7);
    }
    SECTION(rate_matched ? "rate-matched: decay" : "j* = 0: decay") {
      const DesiredSignals b = dt.blend(20.0);
      CHECK(b.x.norm() + b.v.norm() + b.a.norm() + b.j.norm() + b.s.norm() < 1e-8);
      CHECK(std::abs(b.psi) + std::abs(b.psi_dot) + std::abs(b.psi_ddot) < 1e-8);
      const DesiredSignals d = xd(20.0), r = ref(20.0);
      CHECK((d.x - r.x).norm() < 1e-8);
      CHECK(std::abs(d.psi - r.psi) < 1e-8);
    }
  }
}

TEST_CASE("DT from q0 and -q0 gives the same desired signals", "[control][dt]") {
  const Reference circle(CircleReference{Vector3d(0, 0, 1), 1.2, 0.9}, HeadingReference{-3.0, 0.4});
  for (unsigned seed = 20; seed < 30; ++seed) {
    const Start st = random_start(seed);
    for (bool rm : {false, true}) {
      const DtShaping a = DtShaping::build({true, 1.5, 8.0, rm}, circle.evaluate(0), st.x0, st.v0, st.q0, st.w0,
                                           kG, false);
      const DtShaping b = DtShaping::build({true, 1.5, 8.0, rm}, circle.evaluate(0), st.x0, st.v0,
                                           negated(st.q0), st.w0, kG, false);
      for (double t : {0.0, 0.4, 3.0}) {
        const DesiredSignals da = a.apply(circle.evaluate(t), t), db = b.apply(circle.evaluate(t), t);
        CHECK((da.x - db.x).norm() + (da.v - db.v).norm() + (da.a - db.a).norm() < 1e-12);
        CHECK((da.j - db.j).norm() + (da.s - db.s).norm() < 1e-11);
        CHECK(std::abs(da.psi - db.psi) + std::abs(da.psi_dot - db.psi_dot) < 1e-12);
        CHECK(std::abs(da.psi_ddot - db.psi_ddot) < 1e-12);
      }
    }
  }
}

TEST_CASE("DT disabled returns the reference unchanged, and bad parameters throw", "[control][dt]") {
  const TestReference ref;
  const Start st = random_start(3);
  const DtShaping off = DtShaping::build({false, 2.0, 0.0, true}, ref(0.0), st.x0, st.v0, st.q0, st.w0, kG, false);
  CHECK_FALSE(off.enabled());
  for (double t : {0.0, 1.0}) {
    const DesiredSignals r = ref(t), d = off.apply(r, t);
    CHECK((d.x == r.x && d.v == r.v && d.a == r.a && d.j == r.j && d.s == r.s));
    CHECK((d.psi == r.psi && d.psi_dot == r.psi_dot && d.psi_ddot == r.psi_ddot));
  }
  const DesiredSignals r0 = ref(0.0);
  STATIC_REQUIRE(noexcept(off.apply(r0, 0.0)));
  STATIC_REQUIRE(noexcept(off.blend(0.0)));

  using Catch::Contains;
  auto build = [&](DtShapingParams p, double g) {
    return DtShaping::build(p, ref(0.0), st.x0, st.v0, st.q0, st.w0, g, false);
  };
  CHECK_THROWS_WITH(build({true, 0.0, 0.0, false}, kG), Contains("a must be > 0"));
  CHECK_THROWS_WITH(build({true, -1.0, 0.0, false}, kG), Contains("a must be > 0"));
  CHECK_THROWS_WITH(build({true, 2.0, -1.0, false}, kG), Contains("s0"));
  CHECK_THROWS_WITH(build({true, 2.0, 0.0, false}, 0.0), Contains("gravity"));
}

TEST_CASE("DT minimum-thrust bound", "[control][dt]") {
  SECTION("closed form at 170 deg, s0 = g: g cos(85 deg) = 0.855 m/s^2") {
    CHECK(dt_min_thrust_bound(kG, kG, 170 * kPi / 180) == Approx(kG * std::cos(85 * kPi / 180)).epsilon(1e-12));
    CHECK(dt_min_thrust_bound(kG, kG, 170 * kPi / 180) == Approx(0.85).margin(0.01));
    CHECK(dt_min_thrust_bound(kG, kG, kPi) < 1e-15);
    CHECK(dt_min_thrust_bound(kG, kG, 0.0) == kG);
  }
  SECTION("grid minimum of ||a_d + g e_z|| along the DT path from rest at a hover reference") {
    const Reference hover(HoverReference{Vector3d(0.5, 0.5, 2.0)});
    const Vector3d axis = Vector3d(0.6, -0.8, 0.0);
    for (double s0 : {kG, 0.6 * kG, 1.4 * kG}) {
      for (double deg : {20.0, 60.0, 90.0, 120.0, 150.0, 170.0, 179.0}) {
        const double th = deg * kPi / 180;
        const Quat q0 = q_axis(axis, th) * q_z(0.7);
        REQUIRE(tilt_angle(q0) == Approx(th).epsilon(1e-12));
        const DtShaping dt = DtShaping::build({true, 2.0, s0, false}, hover.evaluate(0), Vector3d(0.5, 0.5, 2.0),
                                              Vector3d::Zero(), q0, Vector3d::Zero(), kG, false);
        auto thrust = [&](double t) { return (dt.apply(hover.evaluate(t), t).a + kG * e_z()).norm(); };
        // Coarse grid, then golden-section refinement of the grid minimum (‖u_d‖ is smooth and unimodal
        // within ±1 grid step of it) so grid resolution does not enter the comparison.
        const double step = 1e-3;
        double t_min = 0, min_norm = INFINITY;
        for (double t = 0; t <= 10.0; t += step) {
          const double v = thrust(t);
          if (v < min_norm) min_norm = v, t_min = t;
        }
        double lo = std::max(0.0, t_min - step), hi = t_min + step;
        const double phi = 0.5 * (std::sqrt(5.0) - 1);
        for (int it = 0; it < 80; ++it) {
          const double m1 = hi - phi * (hi - lo), m2 = lo + phi * (hi - lo);
          if (thrust(m1) < thrust(m2))
            hi = m2;
          else
            lo = m1;
        }
        min_norm = std::min(min_norm, thrust(0.5 * (lo + hi)));
        const double bound = dt_min_thrust_bound(s0, kG, th);
        INFO("s0 " << s0 << " theta0 " << deg << " deg: min " << min_norm << " at t = " << t_min
                   << ", bound " << bound);
        CHECK(min_norm >= bound * (1 - 1e-12));
        // Attained when f* ∈ [−0.406, 1], i.e. always for s0 = g or θ0 ≥ 90° (SPEC §3).
        if (s0 == kG || deg >= 90.0) CHECK(min_norm <= bound * (1 + 1e-9));
        // Exact path minimum: u_d = g e_z + f Δ, Δ = s0 b3₀ − g e_z, f ∈ [−3e⁻², 1]; nearest point to 0.
        const Vector3d Delta = s0 * body_z(q0) - kG * e_z();
        const double f_star = -kG * Delta.z() / Delta.squaredNorm();
        const double f = std::clamp(f_star, -3 * std::exp(-2.0), 1.0);
        CHECK(min_norm == Approx((kG * e_z() + f * Delta).norm()).epsilon(1e-9));
      }
    }
  }
}
