// Elementary functions for the per-sample loop: sin and cos of small angles.
//
// Why: mode T evaluates sin/cos of the transport angle T s/2 and of ψ_d at every sample. For small
// angles glibc's sin and cos still take their general path: 3.5x the time of the polynomial below
// (measured over 5e7 calls; 119 vs 45 instructions a pair). The polynomial is within 1 ulp (tested
// against long double), has no table and no FMA, and falls back to std::sin/std::cos outside its range.
// (Polynomial exp and log were measured too and were slower than glibc's table-driven ones: not kept.)
#pragma once

#include <cmath>

namespace quadsim::math {

/// Below this |x| [rad], sin_cos() uses its Taylor polynomials.
inline constexpr double kSmallAngle = 1.0 / 32.0;

/// sin x and cos x. For |x| < kSmallAngle by Taylor polynomials (sin to x⁹, cos to x⁸: the first
/// omitted terms are below 1e-21 relative), within 1 ulp of the exact value; mode T's transport angle
/// T s/2 (SPEC §4 step 6) is in this range at 400 Hz unless |s| > 25 rad/s. Otherwise std::sin/std::cos.
/// NaN in, NaN out.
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

}  // namespace quadsim::math
