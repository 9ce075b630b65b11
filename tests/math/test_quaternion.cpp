// Tests for SPEC.md §0 quaternion helpers, against independent formulas.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "quadsim/math/quaternion.hpp"

using namespace quadsim::math;

namespace {
Quat random_unit(unsigned seed) {
  srand(seed);
  Vector4d v = Vector4d::Random();
  v.normalize();
  return quat(v[0], v[1], v[2], v[3]);
}
}  // namespace

TEST_CASE("R(q) matches the sandwich product q [0, v] q*", "[math][quaternion]") {
  for (unsigned s = 1; s < 20; ++s) {
    const Quat q = random_unit(s);
    const Vector3d v(0.3, -1.2, 2.5);
    const Vector3d sandwich = (q * pure(v) * q.conjugate()).vec();
    CHECK((rotation(q) * v - sandwich).norm() < 1e-14);
    CHECK((rotation(q) - q.toRotationMatrix()).norm() < 1e-14);
    CHECK((body_z(q) - rotation(q).col(2)).norm() < 1e-15);
    // Sign flip: q and -q are the same rotation.
    const Quat mq = quat(-q.w(), -q.x(), -q.y(), -q.z());
    CHECK((rotation(mq) - rotation(q)).norm() < 1e-15);
  }
}

TEST_CASE("Hamilton product written out", "[math][quaternion]") {
  const Quat a = random_unit(3), b = random_unit(4);
  const Quat p = a * b;
  // [a0 b0 − a·b ; a0 b + b0 a + a × b]
  CHECK(p.w() == Approx(a.w() * b.w() - a.vec().dot(b.vec())).margin(1e-15));
  CHECK((p.vec() - (a.w() * b.vec() + b.w() * a.vec() + a.vec().cross(b.vec()))).norm() < 1e-15);
  // i * j = k (Hamilton), not -k (JPL).
  const Quat k = quat(0, 1, 0, 0) * quat(0, 0, 1, 0);
  CHECK(k.z() == Approx(1.0));
}

TEST_CASE("p_between and p_min rotate a onto b minimally", "[math][quaternion]") {
  const Vector3d a = Vector3d(0.2, -0.5, 0.8).normalized();
  const Vector3d b = Vector3d(-0.7, 0.1, -0.3).normalized();
  const Quat p = p_between(a, b);
  CHECK(std::abs(p.norm() - 1.0) < 1e-15);
  CHECK((rotation(p) * a - b).norm() < 1e-14);
  // Minimal: the rotation angle equals the angle between the vectors; axis ⟂ both.
  CHECK(rotation_angle(p) == Approx(std::acos(a.dot(b))).epsilon(1e-12));
  CHECK(std::abs(p.vec().dot(a)) < 1e-14);
  const Quat pm = p_min(b);
  CHECK((rotation(pm) * e_z() - b).norm() < 1e-14);
  CHECK((to_wxyz(pm) - to_wxyz(p_between(e_z(), b))).norm() < 1e-14);
}

TEST_CASE("heading is the twist about inertial z", "[math][quaternion]") {
  // GIVEN q = p_min(n) ⊗ q_z(ψ), WHEN heading is taken, THEN it returns ψ (wrapped).
  for (double psi : {-3.0, -1.0, 0.0, 0.5, 2.9}) {
    const Vector3d n = Vector3d(0.3, 0.4, 0.5).normalized();
    const Quat q = p_min(n) * q_z(psi);
    CHECK(wrap(heading(q)) == Approx(psi).margin(1e-12));
    const Quat mq = quat(-q.w(), -q.x(), -q.y(), -q.z());
    CHECK(wrap(heading(mq)) == Approx(psi).margin(1e-12));
  }
  CHECK(wrap(kPi) == Approx(-kPi));
  CHECK(wrap(-kPi) == Approx(-kPi));
  CHECK(wrap(7.0) == Approx(7.0 - 2 * kPi));
}

SCENARIO("inverse_norm and normalized: 1/sqrt by a series near 1, exact elsewhere", "[math][quaternion]") {
  GIVEN("squared norms across the series' range and both sides of its edge") {
    double worst_series = 0.0, worst_exact = 0.0;  // relative errors against long double
    for (int i = -2000; i <= 2000; ++i) {
      for (double scale : {1e-17, 1e-14, 1e-11, 5e-9, 9.99e-9, 1.001e-8, 1e-6, 1e-3, 0.3}) {
        const double n2 = 1.0 + i * scale / 2000.0;
        const long double ref = 1.0L / std::sqrt(static_cast<long double>(n2));
        const double err = static_cast<double>(std::abs((inverse_norm(n2) - ref) / ref));
        double& worst = std::abs(n2 - 1.0) < 1e-8 ? worst_series : worst_exact;
        worst = std::max(worst, err);
      }
    }
    THEN("the series rounds correctly (half an ulp) and the exact branch is within an ulp") {
      INFO("worst relative errors: series " << worst_series << ", exact " << worst_exact);
      CHECK(worst_series <= 1.12e-16);
      CHECK(worst_exact <= 2.3e-16);
    }
  }
  GIVEN("quaternions slightly off unit norm (as after an integration period) and far from it") {
    for (unsigned seed = 1; seed < 200; ++seed) {
      const Quat u = random_unit(seed);
      for (double stretch : {1.0, 1.0 + 3e-11, 1.0 - 4e-9, 1.0 + 2e-8, 0.5, 3.0}) {
        const Quat q(u.w() * stretch, u.x() * stretch, u.y() * stretch, u.z() * stretch);
        const Quat n = normalized(q);
        const Quat e = q.normalized();  // Eigen: sqrt and four divisions
        THEN("it is unit and equals Eigen's to rounding, the sign kept") {
          CHECK(std::abs(n.squaredNorm() - 1.0) < 5e-16);
          CHECK((n.coeffs() - e.coeffs()).cwiseAbs().maxCoeff() < 3e-16);
        }
      }
    }
  }
  GIVEN("a zero quaternion") {
    THEN("the result is not finite (precondition violated), not silently zero") {
      CHECK_FALSE(normalized(Quat(0, 0, 0, 0)).coeffs().allFinite());
    }
  }
}

TEST_CASE("q_axis and skew", "[math][quaternion]") {
  const Vector3d a = Vector3d(1, 2, 3).normalized();
  const Quat q = q_axis(a, 0.7);
  CHECK((q.toRotationMatrix() - Eigen::AngleAxisd(0.7, a).toRotationMatrix()).norm() < 1e-14);
  const Vector3d v(0.4, -2, 1), w(3, 1, -1);
  CHECK((skew(v) * w - v.cross(w)).norm() < 1e-15);
  CHECK(tilt_angle(q_axis(Vector3d::UnitX(), 0.5)) == Approx(0.5));
}

SCENARIO("AngleBound decides rotation_angle(q) <= θ without an atan2", "[math][quaternion]") {
  GIVEN("random unit quaternions, both signs, and thresholds across (0, 2π)") {
    int decided = 0;
    for (unsigned s = 1; s < 400; ++s) {
      const Quat q = random_unit(s);
      const Quat mq(-q.w(), -q.x(), -q.y(), -q.z());
      for (double theta : {1e-3, 0.017, 0.5, 1.0, 2.0, 3.0, 3.14159, kPi, 4.0, 6.0}) {
        const double angle = rotation_angle(q);
        if (std::abs(angle - theta) < 1e-12) continue;  // rounding decides at the boundary itself
        const AngleBound b(theta);
        CHECK(b.holds(q) == (angle <= theta));
        CHECK(b.holds(mq) == (angle <= theta));  // q and −q are the same rotation
        ++decided;
      }
    }
    THEN("every case was decided") { CHECK(decided > 3900); }
  }
  GIVEN("rotations just inside and just outside a 1 degree bound") {
    const double theta = kPi / 180.0;
    const AngleBound b(theta);
    const Vector3d axis = Vector3d(1, -2, 0.5).normalized();
    const Quat inside(Eigen::AngleAxisd(theta * (1 - 1e-9), axis));
    const Quat outside(Eigen::AngleAxisd(theta * (1 + 1e-9), axis));
    THEN("they fall on the right sides") {
      CHECK(b.holds(inside));
      CHECK_FALSE(b.holds(outside));
      CHECK(b.holds(Quat::Identity()));
    }
  }
  GIVEN("a NaN quaternion (an undefined error)") {
    Quat n;
    n.coeffs().setConstant(std::nan(""));
    THEN("no bound holds, not even θ >= π") {
      CHECK_FALSE(AngleBound(0.1).holds(n));
      CHECK_FALSE(AngleBound(4.0).holds(n));
      CHECK(AngleBound(4.0).holds(quat(0, 1, 0, 0)));  // a half turn is within θ >= π
      CHECK_FALSE(AngleBound(3.0).holds(quat(0, 1, 0, 0)));
    }
  }
}

SCENARIO("heading_error_sin_cos equals sin/cos of psi - heading(q)", "[math][quaternion]") {
  GIVEN("random attitudes of both signs and headings across several turns") {
    for (unsigned s = 1; s < 300; ++s) {
      const Quat q = random_unit(s);
      const Quat mq(-q.w(), -q.x(), -q.y(), -q.z());
      // including small headings, both sides of sin_cos's polynomial threshold
      for (double psi : {-7.0, -3.1, -0.4, 0.0, 0.9, 2.5, 6.5, 1e-3, -0.02, 0.031, 0.032, -0.0313}) {
        double se = 0, ce = 0, sm = 0, cm = 0;
        heading_error_sin_cos(q, psi, se, ce);
        heading_error_sin_cos(mq, psi, sm, cm);
        CHECK(se == Approx(std::sin(psi - heading(q))).margin(1e-13));
        CHECK(ce == Approx(std::cos(psi - heading(q))).margin(1e-13));
        CHECK(sm == Approx(se).margin(1e-15));  // q and −q: heading differs by 2π only
        CHECK(cm == Approx(ce).margin(1e-15));
      }
    }
  }
  GIVEN("a half turn about a horizontal axis (q0 = q3 = 0, heading 0 by atan2(0, 0))") {
    double se = 0, ce = 0;
    heading_error_sin_cos(quat(0, 1, 0, 0), 0.7, se, ce);
    THEN("the error is ψ itself") {
      CHECK(se == Approx(std::sin(0.7)));
      CHECK(ce == Approx(std::cos(0.7)));
    }
  }
}
