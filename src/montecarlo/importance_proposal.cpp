// The pieces of the importance sampler that are formulas (importance.hpp): the defensive mixture
// proposal q(u) = δ + (1 − δ) ∏_k Beta(u_k; a_k, b_k) — its density, sampling and JSON — and the
// estimates: the weighted mean of w·1[event] with its sample standard error, normal interval, effective
// number of hits, Pareto k̂ (pareto_k.hpp) and exact bound U_CP(hits, N)/δ; the binomial estimate with
// Clopper–Pearson's interval; and plain Monte-Carlo's flights for a coefficient of variation. Beta densities and quantiles are
// Boost.Math's; the exact bounds verify::clopper_pearson*.
#include <algorithm>
#include <boost/math/distributions/beta.hpp>
#include <cmath>

#include "importance_internal.hpp"
#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo::importance {

using nlohmann::json;
using internal::kInf;

namespace {

// A Beta density unbounded at an edge (shape < 1 at u = 0 or 1) is +inf there instead of an exception.
using BetaPolicy = boost::math::policies::policy<boost::math::policies::overflow_error<boost::math::policies::ignore_error>>;
using Beta = boost::math::beta_distribution<double, BetaPolicy>;

}  // namespace

Proposal Proposal::uniform(int dim, double defensive) {
  Proposal q;
  q.a.assign(static_cast<std::size_t>(dim), 1.0);
  q.b.assign(static_cast<std::size_t>(dim), 1.0);
  q.defensive = defensive;
  return q;
}

double Proposal::density(const double* u) const {
  double prod = 1.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] == 1.0 && b[k] == 1.0) continue;  // exactly 1 on [0, 1]
    prod *= boost::math::pdf(Beta(a[k], b[k]), std::clamp(u[k], 0.0, 1.0));
  }
  return defensive + (1.0 - defensive) * prod;
}

void Proposal::sample(RunRng& rng, double* u) const {
  const bool from_uniform = rng.uniform() < defensive;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double v = rng.uniform();
    u[k] = from_uniform || (a[k] == 1.0 && b[k] == 1.0) ? v : boost::math::quantile(Beta(a[k], b[k]), v);
  }
}

json Proposal::to_json(const std::vector<std::string>& names) const {
  json coords = json::array();
  for (std::size_t k = 0; k < a.size(); ++k)
    coords.push_back({{"name", k < names.size() ? names[k] : "u" + std::to_string(k)},
                      {"a", a[k]},
                      {"b", b[k]},
                      {"mean", a[k] / (a[k] + b[k])}});
  return {{"family", "defensive mixture: q(u) = delta + (1 - delta) * prod_k Beta(u_k; a_k, b_k) on [0,1]^dim"},
          {"defensive", defensive},
          {"coordinates", coords}};
}

Estimate weighted_estimate(const std::vector<double>& y, double defensive) {
  Estimate e;
  e.n = y.size();
  if (e.n == 0) return e;
  double sum = 0, sum_sq = 0;
  for (double v : y) {
    sum += v;
    sum_sq += v * v;
    if (v > 0) {
      ++e.hits;
      e.max_weight = std::max(e.max_weight, v);
    }
  }
  e.p = sum / static_cast<double>(e.n);
  if (e.n >= 2) {
    double ss = 0;  // two-pass variance
    for (double v : y) ss += (v - e.p) * (v - e.p);
    e.se = std::sqrt(ss / static_cast<double>(e.n - 1) / static_cast<double>(e.n));
    e.cv = e.p > 0 ? e.se / e.p : std::nan("");
    e.lo95 = std::max(0.0, e.p - 1.959963984540054 * e.se);
    e.hi95 = std::min(1.0, e.p + 1.959963984540054 * e.se);
  }
  e.ess = sum_sq > 0 ? sum * sum / sum_sq : 0.0;
  const ParetoK pk = pareto_k_hat(y);
  e.pareto_k = pk.k;
  e.pareto_k_tail = pk.tail;
  e.upper95_exact = std::min(1.0, verify::clopper_pearson_upper(e.hits, e.n, 0.95) / defensive);
  return e;
}

Estimate binomial_estimate(std::uint64_t k, std::uint64_t n) {
  Estimate e;
  e.n = n;
  e.hits = k;
  if (n == 0) return e;
  e.p = static_cast<double>(k) / static_cast<double>(n);
  e.se = std::sqrt(e.p * (1.0 - e.p) / static_cast<double>(n));
  e.cv = e.p > 0 ? e.se / e.p : std::nan("");
  const verify::Interval ci = verify::clopper_pearson(k, n, 0.95);
  e.lo95 = ci.lo;
  e.hi95 = ci.hi;
  e.upper95_exact = verify::clopper_pearson_upper(k, n, 0.95);
  e.ess = static_cast<double>(k);
  e.max_weight = k > 0 ? 1.0 : 0.0;
  return e;
}

double uniform_flights_for_cv(double p, double cv) {
  if (!(p > 0)) return kInf;
  return (1.0 - p) / (p * cv * cv);
}

}  // namespace quadsim::montecarlo::importance
