// The Pareto-k̂ diagnostic (montecarlo/pareto_k.hpp) on samples of known tail shape: generalized Pareto
// draws of shape k ∈ {0.2, 0.5, 0.9} (inverse CDF σ((1 − U)^(−k) − 1)/k), the exponential (k = 0) and
// the uniform (bounded: k = −1), each from a fixed RunRng stream; its preconditions; and the fit itself
// against a pure-Python transcription of ArviZ's `_gpdfit` (v0.22) on one fixed sample.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "quadsim/montecarlo/pareto_k.hpp"
#include "quadsim/montecarlo/rng.hpp"

using namespace quadsim::montecarlo;

namespace {

constexpr std::size_t kDraws = 20000;  // PSIS tail M = ⌈min(4000, 3√20000)⌉ = 425 points

/// n draws of the GPD(k, σ) (k = 0: the exponential), one RunRng stream per (seed, k).
std::vector<double> gpd_sample(double k, double sigma, std::size_t n, std::uint64_t seed) {
  RunRng rng(seed, 0, 77);
  std::vector<double> x(n);
  for (double& v : x) {
    const double one_minus_u = 1.0 - rng.uniform();  // in (0, 1]
    v = k == 0.0 ? -sigma * std::log(one_minus_u) : sigma * (std::pow(one_minus_u, -k) - 1.0) / k;
  }
  return x;
}

/// Allowed |k̂ − k| for a fit to M tail points: 4 asymptotic standard deviations of the maximum-likelihood
/// shape, (1 + k)/√M (Smith 1987; a true k falls outside with probability ~6e-5), plus the shift the
/// prior's 10 pseudo-observations at ½ cause, 10·|½ − k|/(M + 10).
double tolerance(double k, std::size_t m) {
  const double md = static_cast<double>(m);
  return 4.0 * (1.0 + k) / std::sqrt(md) + kParetoPriorCount * std::abs(0.5 - k) / (md + kParetoPriorCount);
}

}  // namespace

TEST_CASE("Pareto k-hat recovers the shape of generalized Pareto samples", "[montecarlo][pareto_k]") {
  REQUIRE(pareto_tail_size(kDraws) == 425);
  REQUIRE(pareto_tail_size(800) == 85);  // the CE final stage of the analytic tests
  REQUIRE(pareto_tail_size(20) == 4);
  for (const double k : {0.2, 0.5, 0.9}) {
    for (const std::uint64_t seed : {1u, 2u}) {
      const std::vector<double> x = gpd_sample(k, 2.5, kDraws, seed);
      const ParetoK pk = pareto_k_hat(x);
      INFO("k " << k << " seed " << seed << ": k-hat " << pk.k << " on " << pk.tail << " tail points, tolerance "
                << tolerance(k, pk.tail));
      CHECK(pk.tail == 425);
      CHECK(std::abs(pk.k - k) < tolerance(k, pk.tail));
      // The fit alone on all 2000 first draws (no tail selection): tighter, and σ too (its relative sd
      // is √(2(1 + k)/n) to first order (Smith 1987); 5 of them).
      const GpdFit f = gpd_fit(std::vector<double>(x.begin(), x.begin() + 2000));
      CHECK(std::abs(f.k - k) < tolerance(k, 2000));
      CHECK(std::abs(f.sigma / 2.5 - 1.0) < 5.0 * std::sqrt(2.0 * (1.0 + k) / 2000.0));
    }
  }
  // The reliability thresholds separate these shapes: 0.9 is flagged, 0.2 is not.
  CHECK(pareto_k_hat(gpd_sample(0.9, 1.0, kDraws, 3)).k >= kParetoKReliable);
  CHECK(pareto_k_hat(gpd_sample(0.2, 1.0, kDraws, 3)).k < kParetoKGood);
}

TEST_CASE("Pareto k-hat: the exponential gives ~0, a bounded (uniform) sample a negative shape", "[montecarlo][pareto_k]") {
  const ParetoK e = pareto_k_hat(gpd_sample(0.0, 1.0, kDraws, 4));
  INFO("exponential: k-hat " << e.k);
  CHECK(std::abs(e.k) < tolerance(0.0, e.tail));
  RunRng rng(5, 0, 78);
  std::vector<double> u(kDraws);
  for (double& v : u) v = rng.uniform();
  // The excesses of a uniform over a threshold are uniform: GPD k = −1 (σ = the range left), shrunk by the
  // prior to (−425 + 5)/435 = −0.966. The ML asymptotics fail below k = −½, so only the sign is asserted,
  // with a wide margin.
  const ParetoK b = pareto_k_hat(u);
  INFO("uniform: k-hat " << b.k);
  CHECK(b.k < -0.5);
}

TEST_CASE("Pareto k-hat: scale-free, zeros are never tail, and its preconditions give NaN", "[montecarlo][pareto_k]") {
  std::vector<double> x = gpd_sample(0.5, 1.0, 2000, 6);
  const double k = pareto_k_hat(x).k;
  std::vector<double> scaled = x;
  for (double& v : scaled) v *= 1e-4;  // weights ~ 1/q are in any unit
  CHECK(pareto_k_hat(scaled).k == Approx(k).epsilon(1e-9));
  // w·1[event]: the zero terms set S (so M = 425 for S = 20000) but are never in the tail: the fit is to
  // the 425 largest of the 2000 positive values, as excesses over the 426th largest.
  std::vector<double> with_zeros = x;
  with_zeros.resize(kDraws, 0.0);
  const ParetoK z = pareto_k_hat(with_zeros);
  CHECK(z.tail == 425);
  std::vector<double> top = x;
  std::sort(top.begin(), top.end());
  const double cut = top[top.size() - 426];
  std::vector<double> excess;
  for (double v : x)
    if (v > cut) excess.push_back(v - cut);
  CHECK(z.k == Approx(gpd_fit(excess).k).epsilon(1e-12));
  // Fewer positive values than the tail size: all of them are the tail, as excesses over 0.
  std::vector<double> few(kDraws, 0.0);
  for (std::size_t i = 0; i < 100; ++i) few[i * 7] = x[i];
  const ParetoK f = pareto_k_hat(few);
  CHECK(f.tail == 100);
  CHECK(f.k == Approx(gpd_fit(std::vector<double>(x.begin(), x.begin() + 100)).k).epsilon(1e-12));
  // Not computable: fewer than 5 tail points, a short sample, a negative or non-finite value.
  std::vector<double> four(kDraws, 0.0);
  for (std::size_t i = 0; i < 4; ++i) four[i] = 1.0 + static_cast<double>(i);
  CHECK(std::isnan(pareto_k_hat(four).k));
  CHECK(pareto_k_hat(four).tail == 4);
  CHECK(std::isnan(pareto_k_hat(std::vector<double>(x.begin(), x.begin() + 20)).k));  // M = 4
  std::vector<double> bad = x;
  bad[3] = -1.0;
  CHECK(std::isnan(pareto_k_hat(bad).k));
  bad[3] = std::numeric_limits<double>::infinity();
  CHECK(std::isnan(pareto_k_hat(bad).k));
  CHECK(std::isnan(gpd_fit({1.0, 2.0, 3.0, 4.0}).k));
  CHECK(std::isnan(gpd_fit({1.0, 2.0, 0.0, 4.0, 5.0}).k));
}

TEST_CASE("gpd_fit agrees with ArviZ's _gpdfit on fixed samples", "[montecarlo][pareto_k]") {
  // The GPD(k, σ = 2) quantiles at (i + ½)/n, i < n: no random numbers. The expected values are what a
  // line-by-line pure-Python transcription of ArviZ v0.22's `_gpdfit` (grid 30 + ⌊√n⌋, prior_bs 3,
  // prior_k 10, grid weights < 10 ε dropped) returns: k after the prior, σ before it (loo's σ).
  struct Case {
    double k;
    std::size_t n;
    double k_hat, sigma;
  };
  for (const Case& c : {Case{0.7, 50, 0.6615546227225024, 1.9887183116099303},
                        Case{-0.25, 200, -0.19976392862745557, 1.9680085768279556},
                        Case{1.2, 30, 0.9786030140237557, 2.074017413206499}}) {
    std::vector<double> x(c.n);
    for (std::size_t i = 0; i < c.n; ++i) {
      const double p = (static_cast<double>(i) + 0.5) / static_cast<double>(c.n);
      x[i] = 2.0 * std::expm1(-c.k * std::log1p(-p)) / c.k;
    }
    const GpdFit f = gpd_fit(x);
    INFO("k " << c.k << " n " << c.n);
    CHECK(f.k == Approx(c.k_hat).epsilon(1e-10));
    CHECK(f.sigma == Approx(c.sigma).epsilon(1e-10));
  }
}
