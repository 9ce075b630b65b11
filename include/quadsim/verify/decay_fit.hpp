// Exponential decay-rate fit of a Lyapunov trace V(t) — checks Theorem 2's V̇ ≤ −γV (36) against simulation
// (SPEC §4 "Monitor", §7: V decays at ≈ 2.5 1/s for the sim gains vs a certified γ = 0.0625 1/s).
//
// Model: ln V(t) ≈ intercept − rate·t, ordinary least squares on the samples with V > floor. Only the contiguous
// leading segment is used: fitting stops at the first sample with V ≤ floor (or non-finite V), because once V reaches
// the noise/round-off floor ln V stops carrying decay information, and a later re-crossing would bias the slope.
// Across the sign-flip instants of D7 V may jump; callers fit each flip-free segment separately.
#pragma once

#include <cstddef>

namespace quadsim::verify {

/// A least-squares fit of ln V against t over a window of samples: the exponential decay rate of V.
struct DecayFit {
  double rate = 0.0;       ///< −d(ln V)/dt [1/s]; > 0 for decay
  double intercept = 0.0;  ///< fitted ln V at t = 0 (V in its own units)
  double r_squared = 0.0;  ///< coefficient of determination of ln V on t (1 if ln V is exactly constant)
  std::size_t points = 0;  ///< samples used
  double t_start = 0.0, t_end = 0.0;  ///< time span of the samples used [s]
  bool valid = false;      ///< ≥ 3 points spanning a nonzero time
};

/// Streaming OLS of ln V on t (numerically stable running means and co-moments; O(1) memory), so a monitor can feed
/// samples one at a time. Accepts samples while V > max(floor, 0); the first rejected sample closes the fit.
class LogLinearFit {
 public:
  explicit LogLinearFit(double floor = 0.0) : floor_(floor > 0.0 ? floor : 0.0) {}

  /// Adds (t [s], V). Returns true if the sample was used (false once closed).
  bool add(double t, double V);
  /// The same with ln V supplied by a caller that has it already. Precondition: log_V == std::log(V)
  /// (it is used only when V is above the floor).
  bool add(double t, double V, double log_V);
  bool closed() const { return closed_; }
  DecayFit result() const;

 private:
  double floor_;
  bool closed_ = false;
  std::size_t n_ = 0;
  double t0_ = 0.0, t1_ = 0.0;
  double mean_t_ = 0.0, mean_y_ = 0.0, c_tt_ = 0.0, c_ty_ = 0.0, c_yy_ = 0.0;
};

/// Fit over t[0..n), V[0..n) (see the file comment for the floor rule).
DecayFit fit_log_decay(const double* t, const double* V, std::size_t n, double floor);

/// Whether V(t_i) ≤ V(t_0) e^{−γ(t_i − t_0)} (1 + rel_tol) for every sample (the certified envelope of Theorem 2).
/// worst_ratio (optional) receives max_i V(t_i) / (V(t_0) e^{−γ(t_i − t_0)}) (+inf if V(t_0) = 0 < V(t_i)).
/// True for n = 0. Precondition: t non-decreasing, V ≥ 0, γ ≥ 0.
bool envelope_holds(const double* t, const double* V, std::size_t n, double gamma, double rel_tol,
                    double* worst_ratio = nullptr);

}  // namespace quadsim::verify
