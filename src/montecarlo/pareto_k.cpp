// The Pareto-k̂ diagnostic (pareto_k.hpp): Zhang & Stephens's GPD fit with PSIS's prior on k, and the
// PSIS tail of a sample. Written here: no Debian library fits a GPD this way (a few lines; the algorithm
// and its sources are in the header).
#include "quadsim/montecarlo/pareto_k.hpp"

#include <algorithm>
#include <cmath>

namespace quadsim::montecarlo {

namespace {

/// k(θ) = mean_i ln(1 − θ x_i), the profile maximiser of the shape for a given θ = −k/σ.
double profile_k(double theta, const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += std::log1p(-theta * v);
  return s / static_cast<double>(x.size());
}

}  // namespace

GpdFit gpd_fit(std::vector<double> x) {
  const std::size_t n = x.size();
  if (n < kParetoMinTail) return {};
  for (double v : x)
    if (!(std::isfinite(v) && v > 0)) return {};
  std::sort(x.begin(), x.end());
  const double nd = static_cast<double>(n);
  const std::size_t m = 30 + static_cast<std::size_t>(std::floor(std::sqrt(nd)));
  const double x_max = x.back();
  const double x_quart = x[static_cast<std::size_t>(std::floor(nd / 4.0 + 0.5)) - 1];  // 1-based ⌊n/4 + ½⌋
  std::vector<double> theta(m), log_lik(m);
  double l_max = -std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < m; ++j) {
    const double jj = static_cast<double>(j + 1);
    theta[j] = 1.0 / x_max + (1.0 - std::sqrt(static_cast<double>(m) / (jj - 0.5))) / (3.0 * x_quart);
    const double k = profile_k(theta[j], x);
    // −θ/k > 0 whenever θ ≠ 0 (k has the opposite sign of θ); θ = 0 exactly (k = 0) has no term: weight 0.
    const double ratio = -theta[j] / k;
    log_lik[j] = ratio > 0 && std::isfinite(ratio) ? nd * (std::log(ratio) - k - 1.0) : -std::numeric_limits<double>::infinity();
    l_max = std::max(l_max, log_lik[j]);
  }
  if (!std::isfinite(l_max)) return {};
  // Grid weights ∝ exp(L_j − max L) (= 1/Σ_i exp(L_i − L_j) normalised), the negligible ones dropped.
  std::vector<double> w(m);
  double w_sum = 0;
  for (std::size_t j = 0; j < m; ++j) w_sum += w[j] = std::exp(log_lik[j] - l_max);
  double theta_hat = 0, kept = 0;
  for (std::size_t j = 0; j < m; ++j) {
    if (w[j] / w_sum < 10.0 * std::numeric_limits<double>::epsilon()) continue;
    theta_hat += w[j] * theta[j];
    kept += w[j];
  }
  theta_hat /= kept;
  const double k = profile_k(theta_hat, x);
  GpdFit f;
  f.sigma = -k / theta_hat;
  f.k = (nd * k + kParetoPriorCount * 0.5) / (nd + kParetoPriorCount);  // PSIS's weakly informative prior
  return f;
}

std::size_t pareto_tail_size(std::size_t draws) {
  const double s = static_cast<double>(draws);
  return static_cast<std::size_t>(std::ceil(std::min(s / 5.0, 3.0 * std::sqrt(s))));
}

ParetoK pareto_k_hat(const std::vector<double>& values) {
  ParetoK out;
  for (double v : values)
    if (!(std::isfinite(v) && v >= 0)) return out;
  const std::size_t m = pareto_tail_size(values.size());
  if (m < kParetoMinTail || m >= values.size()) return out;
  std::vector<double> sorted = values;
  // The (M+1)-th largest is the cutoff; only values above it (and above 0) are the tail.
  std::nth_element(sorted.begin(), sorted.end() - static_cast<std::ptrdiff_t>(m + 1), sorted.end());
  const double cutoff = std::max(0.0, *(sorted.end() - static_cast<std::ptrdiff_t>(m + 1)));
  std::vector<double> excess;
  excess.reserve(m);
  for (double v : values)
    if (v > cutoff) excess.push_back(v - cutoff);
  out.tail = excess.size();
  out.k = gpd_fit(std::move(excess)).k;
  return out;
}

}  // namespace quadsim::montecarlo
