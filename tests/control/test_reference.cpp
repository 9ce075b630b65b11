// Tests for the reference generators of SPEC.md §8, against independent properties (hand-computed values,
// geometry, quadrature) and central finite differences of each lower derivative.
#include <catch2/catch.hpp>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "../support/fd_check.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/math/quaternion.hpp"

using namespace quadsim::control;
using quadsim::math::kPi;
using Eigen::Vector3d;

namespace {

VelocityStepsReference three_levels(double rise_time) {
  VelocityStepsReference r;
  r.x0 = Vector3d(0.5, -1.0, 2.0);
  r.levels = {Vector3d(1, 0, 0), Vector3d(1, 2, 0), Vector3d(-1, 0, 0.5)};
  r.switch_times = {1.0, 2.5};
  r.rise_time = rise_time;
  return r;
}

}  // namespace

TEST_CASE("hover: constant position, zero derivatives", "[control][reference]") {
  const Reference ref(HoverReference{Vector3d(1, -2, 3)}, HeadingReference{0.7, 0.0});
  for (double t : {0.0, 1.3, 100.0}) {
    const DesiredSignals d = ref.evaluate(t);
    CHECK(d.x == Vector3d(1, -2, 3));
    CHECK(d.v.norm() + d.a.norm() + d.j.norm() + d.s.norm() == 0.0);
    CHECK(d.psi == 0.7);
    CHECK(d.psi_dot == 0.0);
    CHECK(d.psi_ddot == 0.0);
  }
  STATIC_REQUIRE(noexcept(ref.evaluate(0.0)));
}

TEST_CASE("velocity steps, T_r = 0: piecewise-linear position with exact kinks", "[control][reference]") {
  const Reference ref(three_levels(0.0));
  const VelocityStepsReference p = three_levels(0.0);

  SECTION("hand-computed values") {
    // t = 3: 1 s at v0, 1.5 s at v1, 0.5 s at v2.
    const DesiredSignals d = ref.evaluate(3.0);
    CHECK((d.x - (p.x0 + p.levels[0] * 1.0 + p.levels[1] * 1.5 + p.levels[2] * 0.5)).norm() < 1e-14);
    CHECK(d.v == p.levels[2]);
    CHECK(d.a.norm() + d.j.norm() + d.s.norm() == 0.0);
    CHECK(ref.evaluate(0.0).x == p.x0);
    CHECK(ref.evaluate(0.5).v == p.levels[0]);
    CHECK(ref.evaluate(2.0).v == p.levels[1]);
  }
  SECTION("continuous position, one-sided slopes equal the adjacent levels") {
    const double h = 1e-6;
    for (std::size_t i = 0; i < p.switch_times.size(); ++i) {
      const double ti = p.switch_times[i];
      const Vector3d xl = ref.evaluate(ti - h).x, x0 = ref.evaluate(ti).x, xr = ref.evaluate(ti + h).x;
      CHECK(((x0 - xl) / h - p.levels[i]).norm() < 1e-8);
      CHECK(((xr - x0) / h - p.levels[i + 1]).norm() < 1e-8);
      CHECK((xr - xl).norm() < 3 * h * 3.0);  // no jump: only the O(h) drift at ≤ 3 m/s
    }
  }
  SECTION("finite differences inside the segments") {
    for (double t : {0.4, 1.7, 2.9, 4.0}) quadsim::testing::check_derivatives([&](double s) { return ref.evaluate(s); }, t, 1.0, 1.0);
  }
}

TEST_CASE("velocity steps, T_r > 0: septic smoothstep", "[control][reference]") {
  const double Tr = 0.4;
  const VelocityStepsReference p = three_levels(Tr);
  const Reference ref(p);
  const double t1 = p.switch_times[0];
  const Vector3d dv1 = p.levels[1] - p.levels[0];

  SECTION("at tau = 1 the velocity is the new level and x matches the tau >= 1 branch") {
    const double t = t1 + Tr;
    const DesiredSignals in = ref.evaluate(t - 1e-12), at = ref.evaluate(t);
    const Vector3d x_branch = p.x0 + p.levels[0] * t + dv1 * (t - t1 - Tr / 2);
    CHECK((in.x - x_branch).norm() < 1e-11);
    CHECK((at.x - x_branch).norm() < 1e-13);
    CHECK((in.v - p.levels[1]).norm() < 1e-9);
    CHECK(at.v == p.levels[1]);
  }
  SECTION("at tau = 1/2 the velocity is halfway (S(τ) + S(1 − τ) = 1)") {
    CHECK((ref.evaluate(t1 + Tr / 2).v - 0.5 * (p.levels[0] + p.levels[1])).norm() < 1e-14);
  }
  SECTION("x over the rise equals the Simpson integral of v") {
    // Composite Simpson is exact up to round-off for this degree-7 polynomial at 400 intervals
    // (error ∝ h⁴ |v⁽⁴⁾| ~ 1e-12); independent of the closed-form ∫S used by the code.
    const int N = 400;
    const double a = t1 - 0.1, b = t1 + Tr + 0.1, hq = (b - a) / N;
    Vector3d integral = Vector3d::Zero();
    for (int k = 0; k <= N; ++k) {
      const double w = (k == 0 || k == N) ? 1.0 : (k % 2 ? 4.0 : 2.0);
      integral += w * ref.evaluate(a + k * hq).v;
    }
    integral *= hq / 3;
    CHECK((ref.evaluate(b).x - ref.evaluate(a).x - integral).norm() < 1e-10);
  }
  SECTION("C4 at both ends of the rise: x..s continuous") {
    for (double te : {t1, t1 + Tr}) {
      const DesiredSignals l = ref.evaluate(te - 1e-10), r = ref.evaluate(te + 1e-10);
      CHECK((l.x - r.x).norm() < 1e-9);
      CHECK((l.v - r.v).norm() < 1e-9);
      CHECK((l.a - r.a).norm() < 1e-6);
      CHECK((l.j - r.j).norm() < 1e-5);
      CHECK((l.s - r.s).norm() < 1e-3);  // snap of size ~ Δv/T_r³ ≈ 31 m/s⁴ is continuous at the ends
    }
  }
  SECTION("finite differences before, inside and after the rises") {
    // Scale: Δv ≈ 2 m/s over T_r ⇒ X = Δv T_r, time scale T_r.
    for (double t : {0.6, 1.03, 1.17, 1.29, 1.38, 1.9, 2.55, 2.71, 2.88, 3.6})
      quadsim::testing::check_derivatives([&](double s) { return ref.evaluate(s); }, t, 2.0 * Tr, Tr);
  }
}

TEST_CASE("sine velocity", "[control][reference]") {
  const SineVelocityReference p{Vector3d(1, 2, -0.5), Vector3d(0.8, -0.5, 0.3), 0.7, 0.4};
  const Reference ref(p, HeadingReference{-1.0, 0.25});
  const double W = 2 * kPi * 0.7;

  CHECK((ref.evaluate(0.0).x - p.x0).norm() < 1e-15);
  const double t = 0.9;
  CHECK((ref.evaluate(t).v - p.amplitude * std::sin(W * t + 0.4)).norm() < 1e-15);
  // Zero-mean velocity: back at x0 after a full period.
  CHECK((ref.evaluate(1 / 0.7).x - p.x0).norm() < 1e-12);
  // Heading ψ = ψ0 + rate t.
  CHECK(ref.evaluate(2.0).psi == Approx(-0.5).margin(1e-15));
  CHECK(ref.evaluate(2.0).psi_dot == 0.25);
  for (double s : {0.0, 0.31, 0.77, 1.5, 4.2})
    quadsim::testing::check_derivatives([&](double u) { return ref.evaluate(u); }, s, 0.8 / W, 1 / W);
}

TEST_CASE("circle", "[control][reference]") {
  const double r = 1.5, w = 0.8;
  const CircleReference p{Vector3d(1, -2, 3), r, w};
  const Reference ref(p, HeadingReference{0.3, -0.2});
  const Vector3d centre = p.x0 - r * Vector3d::UnitX();

  CHECK((ref.evaluate(0.0).x - p.x0).norm() < 1e-15);
  for (double t : {0.0, 0.7, 2.3, 5.0}) {
    const DesiredSignals d = ref.evaluate(t);
    const Vector3d rel = d.x - centre;
    CHECK(rel.norm() == Approx(r).epsilon(1e-14));
    CHECK(rel.z() == 0.0);
    CHECK(d.v.norm() == Approx(r * w).epsilon(1e-14));
    CHECK(std::abs(d.v.dot(rel)) < 1e-14);
    CHECK((d.a + w * w * rel).norm() < 1e-14);  // centripetal
    CHECK(rel.cross(d.v).z() > 0);              // counter-clockwise for ω > 0
    CHECK(d.psi == Approx(0.3 - 0.2 * t).margin(1e-15));
    quadsim::testing::check_derivatives([&](double u) { return ref.evaluate(u); }, t + 0.01, r, 1 / w);
  }
}

TEST_CASE("parameter validation throws std::invalid_argument", "[control][reference]") {
  using Catch::Contains;
  auto steps = three_levels(0.2);

  auto bad = steps;
  bad.switch_times = {1.0};
  CHECK_THROWS_WITH(Reference(bad), Contains("levels.size() - 1"));
  bad = steps;
  bad.switch_times = {1.0, 1.0};
  CHECK_THROWS_WITH(Reference(bad), Contains("strictly increasing"));
  bad.switch_times = {2.0, 1.0};
  CHECK_THROWS_AS(Reference(bad), std::invalid_argument);
  bad = steps;
  bad.rise_time = -0.1;
  CHECK_THROWS_WITH(Reference(bad), Contains("rise_time"));
  bad = steps;
  bad.levels.clear();
  bad.switch_times.clear();
  CHECK_THROWS_WITH(Reference(bad), Contains("v_0"));
  bad = steps;
  bad.levels[1].x() = std::nan("");
  CHECK_THROWS_AS(Reference(bad), std::invalid_argument);

  for (double f : {0.0, -1.0, std::nan("")})
    CHECK_THROWS_WITH(Reference(SineVelocityReference{Vector3d::Zero(), Vector3d::Ones(), f, 0.0}),
                      Contains("frequency_hz"));
  CHECK_THROWS_WITH(Reference(CircleReference{Vector3d::Zero(), -1.0, 1.0}), Contains("radius"));
  CHECK_THROWS_AS(Reference(HoverReference{Vector3d(0, INFINITY, 0)}), std::invalid_argument);
  CHECK_THROWS_WITH(Reference(HoverReference{}, HeadingReference{0.0, std::nan("")}), Contains("heading"));

  CHECK_NOTHROW(Reference(steps));
  CHECK_NOTHROW(Reference(three_levels(0.0)));
  CHECK_NOTHROW(Reference(VelocityStepsReference{Vector3d::Zero(), {Vector3d::Ones()}, {}, 0.0}));
}
