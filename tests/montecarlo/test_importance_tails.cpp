// Issue 17: why the CE estimate of the analytic diagonal event (test_importance.cpp) comes out a few
// per cent low with a poor normal coverage — heavy-tailed weights, not a bias (docs/importance.md
// "Accuracy on the analytic diagonal event"). Exact moments of a fitted proposal by quadrature over
// F = {u0 + u1 > 1.98} × [0, 1] (Boost's Gauss–Kronrod in u0, u1; Gauss–Legendre in u2, whose Beta is
// near uniform): E_q[w 1_F] = p and E_q[w² 1_F] = ∫_F 1/q. The Pareto k̂ of the weighted hits tells the
// two replicates apart without the exact variance (pareto_k.hpp).
#include <catch2/catch.hpp>

#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <vector>

#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/montecarlo/pareto_k.hpp"

using namespace quadsim::montecarlo;
using namespace quadsim::montecarlo::importance;

namespace {

constexpr double kP = 2e-4;  // |F| = 0.02²/2
double diagonal_margin(const double* u) { return 1.98 - u[0] - u[1]; }

Evaluator diagonal() {
  return [](const std::vector<double>& pts, std::size_t n, std::vector<PointOutcome>& out) {
    for (std::size_t j = 0; j < n; ++j) out[j] = {diagonal_margin(&pts[j * 3]), true, false};
  };
}

CeResult fit(std::uint64_t seed) {
  CeOptions o;  // as the diagonal case of test_importance.cpp
  o.level_size = 400;
  o.final_size = 800;
  o.seed = seed;
  return cross_entropy(3, diagonal(), o);
}

/// ∫_F g(q(u)) du.
template <class G>
double over_F(const Proposal& q, G g) {
  using GK = boost::math::quadrature::gauss_kronrod<double, 21>;
  using GL = boost::math::quadrature::gauss<double, 24>;
  return GK::integrate([&](double u0) {
    return GK::integrate([&](double u1) {
      return GL::integrate([&](double u2) {
        const double u[3] = {u0, u1, u2};
        return g(q.density(u));
      }, 0.0, 1.0);
    }, 1.98 - u0, 1.0, 4, 1e-7);
  }, 0.98, 1.0, 4, 1e-7);
}

double inverse(double qd) { return std::isfinite(qd) ? 1.0 / qd : 0.0; }

/// (mean of w·1_F over M draws of `sampled`, weighted by 1/`weighted`, − p) / exact se.
double z_fixed(const Proposal& sampled, const Proposal& weighted, long M, double second_moment) {
  long double sum = 0;
  double u[3];
  for (long j = 0; j < M; ++j) {
    RunRng rng(9, static_cast<std::uint64_t>(j), 4242);
    sampled.sample(rng, u);
    if (diagonal_margin(u) < 0) sum += inverse(weighted.density(u));
  }
  const double mean = static_cast<double>(sum / M);
  const double se = std::sqrt((second_moment - kP * kP) / M);
  INFO("mean " << mean << ", exact se " << se);
  return (mean - kP) / se;
}

}  // namespace

TEST_CASE("CE diagonal: a fitted proposal is unbiased against its exact variance, a mis-set mixture weight is not",
          "[montecarlo][importance][analytic]") {
  const Proposal q = fit(102).final_proposal;
  CHECK(over_F(q, [](double) { return 1.0; }) == Approx(kP).epsilon(1e-6));  // the quadrature itself
  const double m2 = over_F(q, inverse);
  const double z = z_fixed(q, q, 200000, m2);
  CHECK(std::abs(z) < 4.0);
  // Negative control: drawn with δ = 0.1, weighted as if δ were 0.2 (the mixture weight applied inconsistently).
  Proposal wrong = q;
  wrong.defensive = 0.2;
  CHECK(std::abs(z_fixed(q, wrong, 200000, m2)) > 10.0);
}

TEST_CASE("CE diagonal: where the fit narrows a Beta, the reported se is far below the exact one (the heavy tail)",
          "[montecarlo][importance][analytic]") {
  // Seed 101's final proposal leaves the triangle's tip u1 < 0.985 to the defensive uniform (u1's Beta has
  // mean 0.993 and sd 0.0035): the exact sd of p̂ under it is ~9.5× the se the replicate reports.
  const CeResult r = fit(101);
  const double var = (over_F(r.final_proposal, inverse) - kP * kP) / static_cast<double>(r.final_points);
  CHECK(r.failure.se * r.failure.se / var < 0.05);  // 0.011: reported se 1.28e-5, exact sd 1.21e-4
  // Seed 102's proposal is benign: the two agree.
  const CeResult b = fit(102);
  const double var_b = (over_F(b.final_proposal, inverse) - kP * kP) / static_cast<double>(b.final_points);
  CHECK(b.failure.se * b.failure.se / var_b == Approx(1.0).epsilon(0.3));  // 0.93
}

TEST_CASE("CE diagonal: Pareto k-hat flags the heavy tails the se missed, and not the benign fit",
          "[montecarlo][importance][analytic][pareto_k]") {
  // The detector must fire and must not, on replicates whose exact variance says whether their se is
  // wrong. k-hat of the final stage's y = w·1_F (the terms whose mean is p̂; PSIS for an integrand h uses
  // the tail of w·h), fitted to the 85 largest of 800. Over seeds 101-124 (docs/importance.md) the three
  // replicates with se²/Var < 0.5 have k-hat 0.49-0.76, the 21 others (se²/Var 0.74-1.16) at most 0.18.
  // Seed 114: se²/Var = 0.013 and k-hat 0.76, past PSIS's 0.7.
  const CeResult h = fit(114);
  const double var_h = (over_F(h.final_proposal, inverse) - kP * kP) / static_cast<double>(h.final_points);
  INFO("seed 114: se^2/Var " << h.failure.se * h.failure.se / var_h << ", k-hat " << h.failure.pareto_k << " on "
                             << h.failure.pareto_k_tail << " tail points, weights' k-hat " << h.failure.pareto_k_weights);
  CHECK(h.failure.se * h.failure.se / var_h < 0.05);
  CHECK(h.failure.pareto_k_tail == pareto_tail_size(800));
  CHECK(h.failure.pareto_k >= kParetoKReliable);
  // Seed 101 (the case above, se²/Var 0.011): k-hat 0.55, past 0.5 (the variance is not shown finite) but
  // short of 0.7 — the band where the text output notes that the se may be too small.
  const CeResult r = fit(101);
  INFO("seed 101: k-hat " << r.failure.pareto_k << ", weights' k-hat " << r.failure.pareto_k_weights);
  CHECK(r.failure.pareto_k >= kParetoKGood);
  // Seed 102 (benign, se²/Var 0.93): k-hat −0.20.
  const CeResult b = fit(102);
  INFO("seed 102: k-hat " << b.failure.pareto_k << ", weights' k-hat " << b.failure.pareto_k_weights);
  CHECK(b.failure.pareto_k < kParetoKGood);
  CHECK(std::isfinite(b.failure.pareto_k_weights));
}
