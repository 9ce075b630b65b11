// Elementary functions for the per-sample loop: sin/cos of small angles, exp and log.
//
// Why: at 400 Hz the controller and the monitor call sin, cos, exp and log once or twice per sample,
// and glibc spends ~100 instructions a call there (its wrappers, error handling and table set-up):
// 15 % of an RK4 flight. These versions are branch-light polynomial evaluations, accurate to 1 ulp
// (tested against long double on dense grids), deterministic (no FMA contraction, no table, the same
// result on every x86-64), and they fall back to the standard library outside their ranges.
// They are not bit-identical to glibc (glibc is correctly rounded in most cases; these are within 1 ulp).
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace quadsim::math {

/// Below this |x| [rad], sin_cos() uses its Taylor polynomials.
inline constexpr double kSmallAngle = 1.0 / 32.0;

/// sin x and cos x. For |x| < kSmallAngle by Taylor polynomials (sin to x⁹, cos to x⁸: the first
/// omitted terms are below 1e-21 relative), within 1 ulp of the exact value; mode T's transport angle
/// T s/2 (SPEC §4 step 6) is always in this range at 400 Hz. Otherwise std::sin/std::cos. NaN in, NaN out.
inline void sin_cos(double x, double& s, double& c) {
  if (std::abs(x) < kSmallAngle) {
    const double x2 = x * x;
    s = x + x * (x2 * (-1.0 / 6.0 + x2 * (1.0 / 120.0 + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362880.0)))));
    c = 1.0 + x2 * (-0.5 + x2 * (1.0 / 24.0 + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40320.0))));
    return;
  }
  s = std::sin(x);
  c = std::cos(x);
}

namespace detail {
// ln 2 split so that k·ln2_hi is exact for |k| < 2¹¹ (ln2_hi has 32 trailing zero bits; fdlibm's split).
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;
inline double bits_to_double(std::uint64_t b) {
  double d;
  std::memcpy(&d, &b, sizeof d);
  return d;
}
inline std::uint64_t double_to_bits(double d) {
  std::uint64_t b;
  std::memcpy(&b, &d, sizeof b);
  return b;
}
}  // namespace detail

/// e^x within 1 ulp for |x| < 700 (results in [1e-304, 1e304], never subnormal); std::exp otherwise
/// (including NaN and ±inf). Method: x = k ln2 + r, |r| ≤ ln2/2 (Cody–Waite reduction, exact), e^r by
/// its Taylor polynomial to r¹³ (truncation < 5e-18 relative), e^x = 2^k e^r by the exponent bits.
inline double exp_fast(double x) {
  if (!(std::abs(x) < 700.0)) return std::exp(x);
  // k = nearest integer to x/ln2 by the 1.5·2⁵² shift (round-to-nearest mode, as everywhere here).
  constexpr double kShift = 6755399441055744.0;  // 1.5 · 2⁵²
  const double kd = (x * 1.4426950408889634 + kShift) - kShift;
  const double r = (x - kd * detail::kLn2Hi) - kd * detail::kLn2Lo;
  const double p =
      r * r *
      (1.0 / 2 +
       r * (1.0 / 6 +
            r * (1.0 / 24 +
                 r * (1.0 / 120 +
                      r * (1.0 / 720 +
                           r * (1.0 / 5040 +
                                r * (1.0 / 40320 +
                                     r * (1.0 / 362880 +
                                          r * (1.0 / 3628800 +
                                               r * (1.0 / 39916800 +
                                                    r * (1.0 / 479001600 + r * (1.0 / 6227020800.0))))))))))));
  const double er = 1.0 + (r + p);
  const auto k = static_cast<std::int64_t>(kd);
  return er * detail::bits_to_double(static_cast<std::uint64_t>(k + 1023) << 52);
}

/// ln x within 1 ulp for normal positive finite x; std::log otherwise (0, negative, subnormal, NaN,
/// inf). Method (fdlibm's e_log.c structure): x = 2^k m, m ∈ [√½, √2), f = m − 1, s = f/(2 + f),
/// ln m = f − f²/2 + s (f²/2 + R(s²)) with R the atanh series 2s²/3 + 2s⁴/5 + … to s²² (truncation
/// < 2e-20 relative, |s| ≤ 0.172), ln x = k ln2 + ln m.
inline double log_fast(double x) {
  std::uint64_t b = detail::double_to_bits(x);
  const std::uint64_t biased = b >> 52;  // sign bit included: negative x gives ≥ 2048
  if (biased == 0 || biased >= 0x7ff) return std::log(x);
  std::int64_t k = static_cast<std::int64_t>(biased) - 1023;
  b = (b & 0x000fffffffffffffULL) | 0x3ff0000000000000ULL;  // m ∈ [1, 2)
  double m = detail::bits_to_double(b);
  if (m > 1.4142135623730951) {
    m *= 0.5;  // exact
    ++k;
  }
  const double f = m - 1.0;  // exact (Sterbenz)
  const double s = f / (2.0 + f);
  const double z = s * s;
  const double R =
      z * (2.0 / 3 +
           z * (2.0 / 5 +
                z * (2.0 / 7 +
                     z * (2.0 / 9 +
                          z * (2.0 / 11 +
                               z * (2.0 / 13 +
                                    z * (2.0 / 15 +
                                         z * (2.0 / 17 + z * (2.0 / 19 + z * (2.0 / 21 + z * (2.0 / 23)))))))))));
  const double hfsq = 0.5 * f * f;
  const double kd = static_cast<double>(k);
  return kd * detail::kLn2Hi - ((hfsq - (s * (hfsq + R) + kd * detail::kLn2Lo)) - f);
}

}  // namespace quadsim::math
