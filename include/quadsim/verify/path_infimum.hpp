// The infimum of ‖u(t)‖ between two controller samples, for Theorem 2's desired-path condition
// inf_t ‖ẍ_d + g e_z‖ > δ (SPEC §3 DT, §4 monitor).
//
// Why between samples: the condition is on the continuous-time desired path, but the monitor sees it
// only at the 400 Hz samples. From a near-inverted start the DT path passes close to u = 0 and its
// direction sweeps ~100° within one period (measured: 553 rad/s at tilt 171°), so the dip is narrower
// than a period and the samples can miss it: the sampled minimum was 0.1001 m/s² where the path's own
// is 0.0904 m/s² (tests/counterexamples/falsify_inside_ud_seed1.json).
//
// How: the controller supplies u = ẍ_d + g e_z and its derivative u̇ = x_d⁽³⁾ at each sample, which
// define the cubic Hermite interpolant H of u on the period. Where d‖u‖²/dt = 2 u·u̇ goes from < 0 to
// > 0 across the period, ‖u‖ has an interior minimum there, and the minimum of ‖H‖ is taken.
// Error model: |u(s) − H(s)| ≤ h⁴/384 · max‖u⁽⁴⁾‖ on the period (the Hermite remainder), so the result
// is within that of the path's infimum over the period (for the DT path, u⁽⁴⁾ = x_d⁽⁶⁾ ~ a⁶‖D‖ ≲ 10³
// m/s⁶, i.e. ≲ 1e-10 m/s² at 400 Hz). A period whose endpoint slopes do not change sign from − to + is
// not searched: an interior minimum there needs ‖u‖ to turn twice within one period, which a path whose
// time scales are those of the reference and of 1/a (≳ 0.1 s) does not do.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace quadsim::verify {

/// The error allowed for the path's infimum [m/s²]: ~100× the Hermite remainder of a DT path at 400 Hz
/// (measured: the 400 Hz estimate of one path was 6.6e-12 above its 12.8 kHz value). A path whose
/// infimum is within this of δ is on the assumption region's boundary: the monitor leaves its ω̃(0)
/// assumption unknown rather than guess the side.
inline constexpr double kPathInfimumTolerance = 1e-9;

/// H(s), s ∈ [0, h]: the cubic Hermite interpolant with H(0) = u0, H'(0) = du0, H(h) = u1, H'(h) = du1.
inline Eigen::Vector3d hermite_point(const Eigen::Vector3d& u0, const Eigen::Vector3d& du0, const Eigen::Vector3d& u1,
                                     const Eigen::Vector3d& du1, double h, double s) {
  const double x = s / h, x2 = x * x, x3 = x2 * x;
  const double h00 = 2 * x3 - 3 * x2 + 1, h10 = x3 - 2 * x2 + x, h01 = -2 * x3 + 3 * x2, h11 = x3 - x2;
  return h00 * u0 + (h10 * h) * du0 + h01 * u1 + (h11 * h) * du1;
}

/// min over s ∈ [0, h] of ‖H(s)‖ (hermite_point), for h > 0. A scan of 32 sub-intervals brackets the
/// minimum, golden-section search refines it to h·1e-12; the endpoints are included. Not for the
/// per-sample path: called only for a period where the slope of ‖u‖² changes sign (rare).
inline double hermite_min_norm(const Eigen::Vector3d& u0, const Eigen::Vector3d& du0, const Eigen::Vector3d& u1,
                               const Eigen::Vector3d& du1, double h) {
  const auto f = [&](double s) { return hermite_point(u0, du0, u1, du1, h, s).squaredNorm(); };
  constexpr int kScan = 32;
  int best = 0;
  double f_best = f(0.0);
  for (int i = 1; i <= kScan; ++i) {
    const double v = f(h * i / kScan);
    if (v < f_best) f_best = v, best = i;
  }
  double lo = h * std::max(best - 1, 0) / kScan, hi = h * std::min(best + 1, kScan) / kScan;
  const double r = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = hi - r * (hi - lo), b = lo + r * (hi - lo), fa = f(a), fb = f(b);
  while (hi - lo > 1e-12 * h) {
    if (fa < fb) hi = b, b = a, fb = fa, a = hi - r * (hi - lo), fa = f(a);
    else lo = a, a = b, fa = fb, b = lo + r * (hi - lo), fb = f(b);
  }
  return std::sqrt(std::min({f_best, fa, fb}));
}

}  // namespace quadsim::verify
