// Tests for math/elementary.hpp against long double references (independent of the double
// polynomials and of glibc's double functions), to the 1-ulp contract, plus the fallbacks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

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


SCENARIO("exp_fast is within 1 ulp of e^x on |x| < 700 and std::exp outside", "[math][elementary]") {
  GIVEN("a dense grid over the whole range and a fine one where the DT blend lives (e^{-a t})") {
    long worst = 0;
    double worst_x = 0;
    auto probe = [&](double x) {
      const double ref = static_cast<double>(std::exp(static_cast<long double>(x)));
      const long u = ulps(exp_fast(x), ref);
      if (u > worst) {
        worst = u;
        worst_x = x;
      }
    };
    for (int i = -700000; i < 700000; ++i) probe(i * 1e-3 + 3.7e-7);
    for (int i = -200000; i <= 200000; ++i) probe(i * 1.25e-4);
    // reduction boundaries: x near k ln2 / 2 for several k
    for (int k = -40; k <= 40; ++k)
      for (double d : {-1e-12, 0.0, 1e-12}) probe(0.5 * k * 0.6931471805599453 + d);
    THEN("the worst case is 1 ulp") {
      INFO("worst at x = " << worst_x);
      CHECK(worst <= 1);
    }
  }
  GIVEN("special values") {
    const double inf = std::numeric_limits<double>::infinity();
    CHECK(exp_fast(0.0) == 1.0);
    CHECK(exp_fast(-inf) == 0.0);
    CHECK(exp_fast(inf) == inf);
    CHECK(std::isnan(exp_fast(std::nan(""))));
    CHECK(exp_fast(-745.0) == std::exp(-745.0));  // subnormal result: the library's
    CHECK(exp_fast(709.5) == std::exp(709.5));
    CHECK(exp_fast(1.0) == Approx(2.718281828459045).epsilon(1e-16));
  }
}

SCENARIO("log_fast is within 1 ulp of ln x for normal x > 0 and std::log otherwise", "[math][elementary]") {
  GIVEN("a logarithmic grid over the normal range and a fine grid around 1 and around √2") {
    long worst = 0;
    double worst_x = 0;
    auto probe = [&](double x) {
      const double ref = static_cast<double>(std::log(static_cast<long double>(x)));
      const long u = ulps(log_fast(x), ref);
      if (u > worst) {
        worst = u;
        worst_x = x;
      }
    };
    for (int i = -307000; i <= 308000; ++i) probe(std::pow(10.0, i * 1e-3 + 1.3e-7));
    for (int i = -100000; i <= 100000; ++i) probe(1.0 + i * 1e-6);
    for (int i = -100000; i <= 100000; ++i) probe(1.4142135623730951 + i * 1e-9);
    for (int i = 1; i <= 1000; ++i) probe(std::nextafter(1.0, 2.0) + i * 2.2e-16);
    THEN("the worst case is 1 ulp") {
      INFO("worst at x = " << worst_x);
      CHECK(worst <= 1);
    }
  }
  GIVEN("exact and special values") {
    const double inf = std::numeric_limits<double>::infinity();
    CHECK(log_fast(1.0) == 0.0);
    CHECK(log_fast(2.0) == Approx(0.6931471805599453).epsilon(1e-16));
    CHECK(log_fast(0.0) == -inf);
    CHECK(std::isnan(log_fast(-1.0)));
    CHECK(std::isnan(log_fast(std::nan(""))));
    CHECK(log_fast(inf) == inf);
    CHECK(log_fast(1e-310) == std::log(1e-310));  // subnormal: the library's
    CHECK(log_fast(std::numeric_limits<double>::max()) == Approx(709.782712893384).epsilon(1e-15));
  }
  GIVEN("exp_fast and log_fast together") {
    for (double x : {-30.0, -2.5, 0.1, 7.0, 300.0}) CHECK(log_fast(exp_fast(x)) == Approx(x).epsilon(1e-15));
  }
}
