// The Pareto-k̂ diagnostic of importance weights (issue 17): how heavy the right tail of the terms
// y_i = w_i·h_i of an importance-sampling mean is, including the part of the tail no draw reached.
//
// Why: `ess` and `max_weight` only describe the draws made. If the distribution of y has a tail
// P(y > t) ~ t^(−1/k), its variance is infinite for k ≥ 1/2 and its mean for k ≥ 1; a sample that has
// not reached the tail shows a small sample variance all the same (docs/importance.md, the diagonal event).
// Pareto smoothed importance sampling (Vehtari, Simpson, Gelman, Yao, Gabry, "Pareto smoothed importance
// sampling", arXiv:1507.02646, 2015/2024) fits a generalized Pareto distribution (GPD) to the largest
// terms and reads k from the fit; its shape k̂ extrapolates from the upper order statistics seen. Their
// thresholds (section 3): k̂ < 0.5, the variance is finite and the central limit theorem applies;
// 0.5 ≤ k̂ < 0.7, finite mean, the plain estimate converges but slowly, its se is noisy; k̂ ≥ 0.7, the
// plain estimate and its se are unreliable at practical sample sizes (kParetoKReliable).
//
// The GPD with location 0, scale σ > 0 and shape k: F(x) = 1 − (1 + k x/σ)^(−1/k) for x ≥ 0 (k = 0: the
// exponential, 1 − e^(−x/σ); k < 0: bounded, x ≤ −σ/k). Its inverse CDF is σ((1 − U)^(−k) − 1)/k.
// Threshold stability: the excesses of a GPD over any threshold are a GPD with the same k, which is why
// only the largest values need to be GPD-like.
//
// The fit (gpd_fit): Zhang & Stephens, "A new and efficient estimation method for the generalized Pareto
// distribution", Technometrics 51(3), 316–325 (2009), whose k is the negative of this one. With θ = −k/σ
// the profile likelihood in θ has k(θ) = mean_i ln(1 − θ x_i) in closed form; they average θ over a grid of
// m = 30 + ⌊√n⌋ points θ_j = 1/x_(n) + (1 − √(m/(j − ½)))/(3 x_(⌊n/4 + ½⌋)) (x sorted ascending, 1-based;
// every θ_j < 1/x_(n), so every 1 − θ_j x_i > 0), weighted by the profile likelihood
// L_j = n (ln(−θ_j/k(θ_j)) − k(θ_j) − 1) normalised (grid weights below 10 ε dropped), then
// k̂ = k(θ̂), σ̂ = −k̂/θ̂. PSIS then shrinks k̂ towards ½ by a weakly informative prior worth 10
// observations: k̂ ← (n k̂ + 10·½)/(n + 10). This is the algorithm of ArviZ's `_gpdfit` and of the loo R
// package's `gpdfit` (grid 30 + ⌊√n⌋ as in current loo and ArviZ; the original paper had 20 + ⌊√n⌋).
//
// The tail (pareto_k_hat): of S values (r_eff = 1: independent draws), the M = ⌈min(S/5, 3√S)⌉ largest,
// as excesses over the (M+1)-th largest value, or over 0 when that is ≤ 0 (the zero terms y = w·0 of
// draws outside the event are never in the tail, as PSIS's cutoff at the smallest positive double).
//
// Asymptotics (for the tests' tolerances): the maximum-likelihood k̂ of M GPD draws has standard deviation
// (1 + k)/√M for k > −½ (Smith 1987, "Estimating tails of probability distributions", Ann. Statist. 15);
// Zhang & Stephens's estimator is close to it. Pure functions (they work on copies of the data).
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

namespace quadsim::montecarlo {

/// PSIS's reliability threshold: k̂ ≥ 0.7 means the plain importance-sampling mean and its standard
/// error are not to be trusted at any practical sample size (Vehtari et al. 2024, section 3).
inline constexpr double kParetoKReliable = 0.7;
/// Below 0.5 the terms have a finite variance (and the standard error is meaningful).
inline constexpr double kParetoKGood = 0.5;
/// Fewest tail points the GPD is fitted to (ArviZ: tail_len ≤ 4 gives no fit); fewer give NaN.
inline constexpr std::size_t kParetoMinTail = 5;
/// Pseudo-observations of the weakly informative prior on k centred on ½ (PSIS, loo, ArviZ).
inline constexpr double kParetoPriorCount = 10.0;

/// A fitted generalized Pareto distribution (location 0): shape k (dimensionless; PSIS's sign, k > 0 a
/// heavy tail) and scale σ (the unit of the data). NaN when not fitted.
struct GpdFit {
  double k = std::numeric_limits<double>::quiet_NaN();
  double sigma = std::numeric_limits<double>::quiet_NaN();
};

/// Zhang & Stephens's empirical-Bayes GPD fit of `excesses` (file comment), with PSIS's prior adjustment of
/// k applied (σ is the fit's before the adjustment, as loo's). Preconditions: at least kParetoMinTail
/// values, every value finite and > 0 (excesses over a threshold, in any order: sorted here; a positive
/// scale factor on the data leaves k unchanged). Otherwise returns NaN for both.
GpdFit gpd_fit(std::vector<double> excesses);

/// PSIS's tail size for S draws: M = ⌈min(S/5, 3√S)⌉ (r_eff = 1).
std::size_t pareto_tail_size(std::size_t draws);

/// The Pareto-k̂ diagnostic of the values (e.g. w_i·1[event_i] of an importance-sampling mean, or the
/// weights w_i themselves; dimensionless, scale-free) and the number of tail points it was fitted to.
struct ParetoK {
  double k = std::numeric_limits<double>::quiet_NaN();  ///< NaN: fewer than kParetoMinTail tail points
  std::size_t tail = 0;                                  ///< tail points (excesses > 0) used
};

/// k̂ of the right tail of `values` (file comment): the GPD fit to the excesses of the pareto_tail_size
/// largest over the next one (or over 0). Preconditions: every value finite and ≥ 0 (NaN otherwise).
ParetoK pareto_k_hat(const std::vector<double>& values);

}  // namespace quadsim::montecarlo
