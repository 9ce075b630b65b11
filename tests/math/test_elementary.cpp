// Tests for math/elementary.hpp against long double references (independent of the double
// polynomial and of glibc's double functions), to the 1-ulp contract, plus the fallback.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "quadsim/math/elementary.hpp"
#include "quadsim/math/quaternion.hpp"

using namespace quadsim::math;
using Eigen::Vector3d;

namespace {
// Distance in units in the last place between two finite doubles of the same sign.
long ulps(double a, double b) {
  if (a == b) return 0;
  long ia, ib;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  return std::labs(ia - ib);
}
}  // namespace

SCENARIO("sin_cos: Taylor polynomials below kSmallAngle, std::sin/cos above", "[math][elementary]") {
  GIVEN("angles across the polynomial range, both signs, up to its edge") {
    long worst_s = 0, worst_c = 0;
    for (int i = 1; i <= 20000; ++i) {
      for (double sign : {1.0, -1.0}) {
        const double x = sign * kSmallAngle * i / 20000.0 * (1.0 - 1e-15);
        double s, c;
        sin_cos(x, s, c);
        // Reference in long double: independent of the double polynomial and of glibc's double sin.
        const double s_ref = static_cast<double>(std::sin(static_cast<long double>(x)));
        const double c_ref = static_cast<double>(std::cos(static_cast<long double>(x)));
        worst_s = std::max(worst_s, ulps(s, s_ref));
        worst_c = std::max(worst_c, ulps(c, c_ref));
      }
    }
    THEN("both are within 1 ulp of the correctly rounded value") {
      CHECK(worst_s <= 1);
      CHECK(worst_c <= 1);
    }
  }
  GIVEN("tiny, zero, large and non-finite angles") {
    double s, c;
    sin_cos(0.0, s, c);
    CHECK(s == 0.0);
    CHECK(c == 1.0);
    sin_cos(1e-300, s, c);
    CHECK(s == 1e-300);
    CHECK(c == 1.0);
    for (double x : {kSmallAngle, 0.2, -1.3, 3.0, 40.0}) {
      sin_cos(x, s, c);
      CHECK(s == std::sin(x));
      CHECK(c == std::cos(x));
    }
    sin_cos(std::nan(""), s, c);
    CHECK(std::isnan(s));
    CHECK(std::isnan(c));
  }
  WHEN("q_axis uses it for a small transport angle") {
    const Vector3d a = Vector3d(-0.3, 0.8, 0.2).normalized();
    const double theta = 2.5e-3 * 1.7;  // T s at 400 Hz and s = 1.7 rad/s
    const Quat q = q_axis(a, theta);
    THEN("it is the rotation by θ about a, of unit norm") {
      const Quat ref(Eigen::AngleAxisd(theta, a));
      CHECK(std::abs(q.w() - ref.w()) < 1e-16);
      CHECK((q.vec() - ref.vec()).norm() < 1e-18);
      CHECK(std::abs(q.norm() - 1.0) < 2e-16);
    }
  }
}
