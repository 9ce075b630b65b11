// Issue 17: cross-entropy importance sampling of rare failures (montecarlo/importance.hpp).
//
// The estimator is checked on analytic rare events of the unit box whose probabilities are known in
// closed form; its standard error against an exact variance computed here by quadrature (Boost's
// Gauss–Kronrod) of ∫_F 1/q; its weights against a negative control (the same acceptance test must
// reject the estimate with the weights forgotten). The flight side: fly_state agrees with fly_run, the
// margin's sign agrees with the monitor's `fails`, results do not depend on the thread count, and a
// small real run on the default study finds the ‖u_d‖ failure.
#include <catch2/catch.hpp>

#include <algorithm>
#include <boost/math/distributions/beta.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <cmath>
#include <numeric>
#include <vector>

#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/fly_state.hpp"
#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/montecarlo/search_space.hpp"
#include "quadsim/verify/statistics.hpp"

using namespace quadsim;
using namespace quadsim::montecarlo;
using namespace quadsim::montecarlo::importance;
using nlohmann::json;

namespace {

// An analytic evaluator: margin(u) of a region of the box, every point judged, "inside" iff u[dim−1] < 0.5.
Evaluator analytic(int dim, std::function<double(const double*)> margin, std::size_t* calls = nullptr) {
  return [=](const std::vector<double>& pts, std::size_t n, std::vector<PointOutcome>& out) {
    if (calls) *calls += n;
    for (std::size_t j = 0; j < n; ++j) {
      const double* u = &pts[j * dim];
      out[j] = {margin(u), true, u[dim - 1] < 0.5};
    }
  };
}

// Corner event F = {u0 < e0 and u1 < e1} in 4 dimensions: p = e0·e1.
constexpr double kE0 = 1e-3, kE1 = 1e-2;
double corner_margin(const double* u) { return std::max(u[0] / kE0 - 1.0, u[1] / kE1 - 1.0); }
// Diagonal event F = {u0 + u1 > 1.98} in 3 dimensions (not a product region): p = 0.02²/2 = 2e-4.
double diagonal_margin(const double* u) { return 1.98 - u[0] - u[1]; }

// The two analytic events with their probabilities, as the CE tests iterate over them.
struct AnalyticEvent {
  const char* name;
  int dim;
  double (*margin)(const double*);
  double p;
};
const AnalyticEvent kAnalyticEvents[] = {{"corner 1e-5", 4, corner_margin, kE0 * kE1},
                                         {"diagonal 2e-4", 3, diagonal_margin, 2e-4}};

// The acceptance test of unbiasedness over repeated seeds: |mean − p| within 4 standard errors of the
// mean, the standard error from the spread of the estimates (an unbiased estimator fails this with
// probability ~6e-5). The normal intervals' coverage is printed, not asserted: the estimator claims no
// exact coverage (the report's exact bound is upper_95_exact). The diagonal event's mean comes out 3-5 %
// low (z ≈ −2.2 to −2.5 at 16-24 seeds) and its intervals covered 75-80 % of those (93.5 % of 400,
// the coverage test below): not a bias but heavy
// tails (docs/importance.md "Accuracy on the analytic diagonal event"): a fit that narrows a Beta leaves
// the triangle's tip to the defensive uniform (w ≈ 1/δ, hit in ~1e-3 of the replicates), e.g. seed 101's
// exact sd of p̂ is 9.5× its reported se. The forgotten-weights control is off by orders of magnitude.
struct Replicates {
  std::vector<double> p, lo, hi;
};
bool accepts(const Replicates& r, double p_true) {
  const double n = static_cast<double>(r.p.size());
  const double mean = std::accumulate(r.p.begin(), r.p.end(), 0.0) / n;
  double ss = 0;
  for (double x : r.p) ss += (x - mean) * (x - mean);
  const double se_mean = std::sqrt(ss / (n - 1) / n);
  std::size_t covered = 0;
  for (std::size_t i = 0; i < r.p.size(); ++i) covered += r.lo[i] <= p_true && p_true <= r.hi[i];
  INFO("mean " << mean << " +- " << se_mean << ", true " << p_true << ", covered " << covered << " of " << n);
  return std::abs(mean - p_true) <= 4.0 * se_mean;
}

json load(const std::string& p) { return json::parse(io::read_text_file(p)); }

// The default study with RK4 (1 substep) flights: the claims' verdicts agree with CVODE's on the default
// study (performance.md) and a flight costs about 1 ms.
io::Config default_rk4_config(double duration = 10.0) {
  json doc = json::parse(io::default_config_text());
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["simulation"]["duration"] = duration;
  return io::parse_config(doc, "<default rk4>");
}

}  // namespace

TEST_CASE("Proposal: density against closed forms and Boost's CDF, sampling by a KS test", "[montecarlo][importance]") {
  Proposal q = Proposal::uniform(2, 0.25);
  const double mid[2] = {0.3, 0.9};
  CHECK(q.density(mid) == 1.0);  // Beta(1,1) mixtures are the nominal density
  q.a = {2.0, 1.0};
  q.b = {3.0, 1.0};
  // Beta(2,3) density 12 u (1 − u)².
  CHECK(q.density(mid) == Approx(0.25 + 0.75 * 12 * 0.3 * 0.7 * 0.7).epsilon(1e-13));
  // q integrates to 1 (quadrature of a 1-d mixture with a narrow Beta).
  Proposal q1 = Proposal::uniform(1, 0.1);
  q1.a = {1.3};
  q1.b = {800.0};
  const double total = boost::math::quadrature::gauss_kronrod<double, 61>::integrate(
      [&](double u) { return q1.density(&u); }, 0.0, 1.0, 15, 1e-12);
  CHECK(total == Approx(1.0).epsilon(1e-8));
  // Samples follow the mixture CDF δu + (1 − δ) I_u(a, b): KS at α = 0.001 (critical 1.95/√n), and a
  // negative control (the Beta alone, no uniform share) that the same test rejects.
  const std::size_t n = 20000;
  std::vector<double> x(n);
  for (std::size_t j = 0; j < n; ++j) {
    RunRng rng(7, j, 5);
    q1.sample(rng, &x[j]);
  }
  std::sort(x.begin(), x.end());
  const boost::math::beta_distribution<double> beta(1.3, 800.0);
  auto ks = [&](double delta) {
    double d = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double f = delta * x[i] + (1 - delta) * boost::math::cdf(beta, x[i]);
      d = std::max({d, std::abs(f - double(i) / n), std::abs(f - double(i + 1) / n)});
    }
    return d;
  };
  CHECK(ks(0.1) < 1.95 / std::sqrt(double(n)));
  CHECK(ks(0.0) > 1.95 / std::sqrt(double(n)));
}

TEST_CASE("Estimates: binomial and weighted formulas against hand computations", "[montecarlo][importance]") {
  const Estimate b = binomial_estimate(3, 1000);
  CHECK(b.p == 0.003);
  CHECK(b.cv == Approx(std::sqrt(0.997 / 3.0)).epsilon(1e-14));  // √((1 − p)/k)
  CHECK(b.lo95 < 0.003);
  CHECK(b.hi95 > 0.003);
  CHECK(uniform_flights_for_cv(1e-4, 0.1) == Approx(999900.0).epsilon(1e-14));
  CHECK(std::isinf(uniform_flights_for_cv(0.0, 0.1)));
  // y = (0, 2, 0, 4): mean 1.5, sample variance (2.25 + 0.25 + 2.25 + 6.25)/3 = 11/3, se = √(11/12).
  const Estimate w = weighted_estimate({0.0, 2.0, 0.0, 4.0}, 0.5);
  CHECK(w.p == 1.5);
  CHECK(w.se == Approx(std::sqrt(11.0 / 12.0)).epsilon(1e-14));
  CHECK(w.cv == Approx(std::sqrt(11.0 / 12.0) / 1.5).epsilon(1e-14));
  CHECK(w.hits == 2);
  CHECK(w.ess == Approx(36.0 / 20.0).epsilon(1e-14));
  CHECK(w.max_weight == 4.0);
  CHECK(w.upper95_exact == 1.0);  // clipped
}

TEST_CASE("Margins: negative exactly when the verdict fails - +inf when not judged", "[montecarlo][importance]") {
  using verify::Outcome;
  CHECK(claim_margin(Outcome::Holds, 0.1, 0.1) == 0.0);
  CHECK(claim_margin(Outcome::Holds, 0.3, 0.1) == Approx(2.0));
  CHECK(claim_margin(Outcome::Fails, 0.05, 0.1) == Approx(-0.5));
  CHECK(claim_margin(Outcome::Fails, std::nan(""), 0.1) == -std::numeric_limits<double>::infinity());
  CHECK(claim_margin(Outcome::Fails, 0.1, 0.1) < 0);  // forced to agree with the verdict
  CHECK(claim_margin(Outcome::NotJudged, 0.01, 0.1) == std::numeric_limits<double>::infinity());
  CHECK(claim_margin(Outcome::Holds, -0.2, 0.0) == 0.0);
  CHECK(has_margin(verify::kUdBounded));
  CHECK(has_margin(verify::kQtilde0Bounded));
  CHECK_FALSE(has_margin(verify::kConverged));
  CHECK_THROWS_WITH(record_margin(RunRecord{}, verify::kConverged, verify::ChecksConfig{}),
                    Catch::Contains("converged has no margin"));
}

TEST_CASE("CE on analytic rare events: unbiased within its own intervals - forgotten weights are rejected",
          "[montecarlo][importance][analytic]") {
  for (const AnalyticEvent& c : kAnalyticEvents) {
    SECTION(c.name) {
      Replicates good, no_weights;
      std::size_t reached = 0, total_cost = 0;
      double mean_cv = 0;
      const int reps = 16;
      for (int s = 1; s <= reps; ++s) {
        CeOptions o;
        o.level_size = 400;
        o.final_size = 800;
        o.seed = 100 + s;
        o.keep_samples = true;
        std::size_t calls = 0;
        const CeResult r = cross_entropy(c.dim, analytic(c.dim, c.margin, &calls), o);
        REQUIRE(calls == r.adaptive_points + r.final_points);
        total_cost += calls;
        reached += r.reached_failure_level;
        REQUIRE(r.failure.hits > 0);
        good.p.push_back(r.failure.p);
        good.lo.push_back(r.failure.lo95);
        good.hi.push_back(r.failure.hi95);
        mean_cv += r.failure.cv / reps;
        // The exact bound is conservative: it must cover p nearly always.
        CHECK(r.failure.upper95_exact >= c.p);
        // Negative control: the weights forgotten (p̃ = hits/N, the rate under q).
        const Estimate nw = binomial_estimate(r.failure.hits, r.final_points);
        no_weights.p.push_back(nw.p);
        no_weights.lo.push_back(nw.lo95);
        no_weights.hi.push_back(nw.hi95);
      }
      INFO(c.name << ": mean CV " << mean_cv << ", mean flights " << total_cost / reps);
      CHECK(reached == reps);        // the levels reach the failure set (the branch the estimate is about)
      CHECK(mean_cv < 0.15);         // and the proposal is good: plain MC would need ~1e7 points for this
      CHECK(accepts(good, c.p));
      CHECK_FALSE(accepts(no_weights, c.p));
    }
  }
}

TEST_CASE("CE: the reported standard error matches the exact variance of the fitted proposal (quadrature)",
          "[montecarlo][importance][analytic]") {
  // 1-d event F = [0, 1e-3): the estimator's exact variance under q is (∫_F 1/q du − p²)/N.
  const double eps = 1e-3;
  double ratio_sum = 0;
  const int reps = 8;
  for (int s = 1; s <= reps; ++s) {
    CeOptions o;
    o.level_size = 300;
    o.final_size = 3000;
    o.seed = s;
    o.keep_samples = true;
    const CeResult r = cross_entropy(1, analytic(1, [=](const double* u) { return u[0] / eps - 1.0; }), o);
    REQUIRE(r.reached_failure_level);
    const Proposal& q = r.final_proposal;
    const double second = boost::math::quadrature::gauss_kronrod<double, 61>::integrate(
        [&](double u) { return 1.0 / q.density(&u); }, 0.0, eps, 8, 1e-9);
    const double var = (second - eps * eps) / o.final_size;
    ratio_sum += r.failure.se * r.failure.se / var / reps;
    // The CV from the kept samples, recomputed here in long double.
    long double sum = 0, ss = 0;
    for (std::size_t j = 0; j < r.final_weights.size(); ++j) sum += r.final_hit[j] ? r.final_weights[j] : 0.0;
    const long double mean = sum / r.final_weights.size();
    for (std::size_t j = 0; j < r.final_weights.size(); ++j) {
      const long double y = r.final_hit[j] ? r.final_weights[j] : 0.0;
      ss += (y - mean) * (y - mean);
    }
    const double se = static_cast<double>(std::sqrt(ss / (r.final_weights.size() - 1) / r.final_weights.size()));
    CHECK(r.failure.p == Approx(static_cast<double>(mean)).epsilon(1e-12));
    CHECK(r.failure.se == Approx(se).epsilon(1e-10));
    CHECK(r.failure.cv == Approx(se / static_cast<double>(mean)).epsilon(1e-10));
  }
  CHECK(ratio_sum == Approx(1.0).epsilon(0.2));  // estimated se² / exact variance, averaged
}

TEST_CASE("CE: deterministic for a seed, different for another - inside-estimate is a sub-event", "[montecarlo][importance]") {
  CeOptions o;
  o.level_size = 200;
  o.final_size = 300;
  o.seed = 3;
  const CeResult a = cross_entropy(4, analytic(4, corner_margin), o);
  const CeResult b = cross_entropy(4, analytic(4, corner_margin), o);
  CHECK(a.failure.p == b.failure.p);
  CHECK(a.final_proposal.a == b.final_proposal.a);
  o.seed = 4;
  CHECK(cross_entropy(4, analytic(4, corner_margin), o).failure.p != a.failure.p);
  CHECK(a.failure_inside.p <= a.failure.p);
  CHECK(a.failure_inside.hits <= a.failure.hits);
  // max_levels 0 is plain Monte-Carlo: weights 1, the binomial estimate.
  o.max_levels = 0;
  o.final_size = 1000;
  const CeResult u = cross_entropy(2, analytic(2, [](const double* x) { return x[0] - 0.1; }), o);
  CHECK(u.levels.empty());
  CHECK(u.failure.p == Approx(binomial_estimate(u.failure.hits, 1000).p).epsilon(1e-15));
  CHECK(u.failure.se == Approx(binomial_estimate(u.failure.hits, 1000).se * std::sqrt(1000.0 / 999.0)).epsilon(1e-12));
  // Bad options name the field.
  o.rho = 0.7;
  CHECK_THROWS_WITH(cross_entropy(2, analytic(2, corner_margin), o), Catch::Contains("rho must be in (0, 0.5]"));
}

TEST_CASE("fly_state records a flight exactly as fly_run does", "[montecarlo][importance][flight]") {
  auto model = io::checked_model(default_rk4_config(2.0));
  MonteCarloConfig mc;
  verify::CheckedSimulator s(model);
  for (std::uint64_t i : {0ULL, 5ULL, 17ULL}) {
    const RunRecord a = fly_run(s, mc, i);
    const RunRecord b = fly_state(s, initial_state_of(mc, i), i);
    CHECK(a.status == b.status);
    CHECK(a.min_ud_norm == b.min_ud_norm);
    CHECK(a.min_qtilde0 == b.min_qtilde0);
    CHECK(a.tilt0_deg == b.tilt0_deg);
    CHECK(a.steps == b.steps);
    CHECK(a.assumptions == b.assumptions);
    for (int c = 0; c < verify::kClaimCount; ++c) CHECK(a.claim[c] == b.claim[c]);
    CHECK(a.not_judged == b.not_judged);
  }
}

TEST_CASE("On flights the margin's sign is the monitor's fails, also for run 9874 of the default study",
          "[montecarlo][importance][flight]") {
  auto model = io::checked_model(default_rk4_config());
  const verify::ChecksConfig checks = model->monitor_setup()->checks;
  MonteCarloConfig mc;  // the default study, seed 1
  verify::CheckedSimulator s(model);
  std::size_t fails = 0;
  for (std::uint64_t i : {9874ULL, 0ULL, 1ULL, 2ULL, 3ULL, 4ULL, 5ULL, 6ULL, 7ULL}) {
    const RunRecord r = fly_run(s, mc, i);
    for (int c : {int(verify::kUdBounded), int(verify::kQtilde0Bounded)}) {
      const double m = record_margin(r, c, checks);
      CHECK((m < 0) == (r.claim[c] == verify::Outcome::Fails));
      fails += m < 0;
    }
  }
  CHECK(fails == 2);  // run 9874 violates both claims (the branch m < 0 is reached)
}

TEST_CASE("Importance study on flights: thread-count independent - the default study's |u_d| failure is found",
          "[montecarlo][importance][flight]") {
  const io::Config config = default_rk4_config();
  auto model = io::checked_model(config);
  const json resolved = io::to_json(config);
  CeOptions o;
  o.level_size = 150;
  o.final_size = 100;
  o.max_levels = 2;
  o.seed = 5;
  const json j1 = importance_study({model, default_study_sampler(), 1, nullptr}, resolved, {verify::kUdBounded}, o);
  const json j2 = importance_study({model, default_study_sampler(), 2, nullptr}, resolved, {verify::kUdBounded}, o);
  CHECK(j1.dump() == j2.dump());
  CHECK(j1["schema"] == "quadsim.importance/1");
  CHECK(j1["claims"]["ud_bounded_away_from_zero"]["flights"]["total"] == 400);

  // A real run: levels of 600 flights reach the failure set of ‖u_d‖ (p ≈ 1e-4) and the final stage hits it.
  o.level_size = 500;
  o.final_size = 500;
  o.max_levels = 6;
  o.seed = 1;
  const json r = importance_study({model, default_study_sampler(), 0, nullptr}, resolved, {verify::kUdBounded}, o);
  const json& c = r["claims"]["ud_bounded_away_from_zero"];
  INFO(c.dump(1));
  CHECK((c["reached_failure_level"] == true || c["stalled"] == true));
  CHECK(c["failure_probability"]["hits"].get<int>() > 0);  // the final stage samples the failure set
  const double p = c["failure_probability"]["p"];
  // Brute force on the same RK4 study: 24 of 200000 (Clopper-Pearson 95 % [7.7e-5, 1.8e-4], docs/performance.md).
  CHECK(p > 1e-5);
  CHECK(p < 1e-3);
  CHECK(c["worst"]["violated"] == true);
  CHECK(c["worst"]["margin"].get<double>() < 0);
  // The Pareto k-hat diagnostic (pareto_k.hpp) next to ess and max_weight: k-hat of the weighted hits, its
  // tail size, the PSIS verdict k-hat < 0.7, and k-hat of all final weights.
  const json& e = c["failure_probability"];
  CHECK(e["pareto_k_tail"].get<std::size_t>() >= kParetoMinTail);
  REQUIRE(e["pareto_k"].is_number());
  CHECK(std::isfinite(e["pareto_k"].get<double>()));
  CHECK(e["pareto_k_reliable"] == (e["pareto_k"].get<double>() < kParetoKReliable));
  REQUIRE(e["pareto_k_weights"].is_number());
  CHECK(std::isfinite(e["pareto_k_weights"].get<double>()));
  CHECK(c["failure_probability_inside"]["pareto_k_weights"] == e["pareto_k_weights"]);
}

// Coverage of the normal 95 % interval by replicate seeds on the two analytic events (each replicate a
// whole cross-entropy run, levels and final stage; seeds 200..399). Measured once over other seeds
// (100..499 for the diagonal, 100..299 for the corner): the diagonal event's intervals covered 374 of
// 400 (93.5 %), the corner's 188 of 200 (94 %), most misses on the low side (the share of F the fitted
// Betas leave to the defensive uniform). The 75-80 % once reported came from 16-24 replicates. The test:
// the coverage is not shown to be below 90 % (the one-sided 99.9 % Clopper–Pearson upper bound of the
// covered fraction reaches 0.90, i.e. at least 166 of 200 covered). For an interval covering 90 % it
// fails with probability 7.8e-4 over the choice of seeds (9e-8 at the measured 93.5 %); it catches an
// interval covering 80 % with probability 0.83, 75 % with 0.996. The Pareto k̂ does not tell the misses:
// over those 600 replicates k̂ ≥ 0.7 in 12, of which 11 covered, so the interval is not widened on it.
// Negative control: the same test rejects the interval of half the width (nominal 68 %).
TEST_CASE("CE analytic events: the normal interval covers at least 90 % by replicate seeds",
          "[montecarlo][importance][analytic]") {
  for (const AnalyticEvent& c : kAnalyticEvents) {
    SECTION(c.name) {
      const std::uint64_t reps = 200;
      std::uint64_t covered = 0, low = 0, high = 0, covered_68 = 0;
      for (std::uint64_t s = 0; s < reps; ++s) {
        CeOptions o;
        o.level_size = 400;
        o.final_size = 800;
        o.seed = 200 + s;
        const CeResult r = cross_entropy(c.dim, analytic(c.dim, c.margin), o);
        REQUIRE(r.reached_failure_level);  // the estimate is the failure level's (the branch judged)
        covered += r.failure.lo95 <= c.p && c.p <= r.failure.hi95;
        low += r.failure.hi95 < c.p;
        high += r.failure.lo95 > c.p;
        covered_68 += std::abs(r.failure.p - c.p) <= 0.98 * r.failure.se;  // the half-width interval (68 %)
      }
      const double upper = verify::clopper_pearson_upper(covered, reps, 0.999);
      INFO(c.name << ": covered " << covered << " of " << reps << " (missed low " << low << ", high " << high
                  << "), 99.9 % upper bound " << upper);
      CHECK(upper >= 0.90);
      CHECK(covered + low + high == reps);
      // Negative control: the interval of half the width (nominal 68 %) is shown to cover less than 90 %.
      INFO("half-width interval: covered " << covered_68);
      CHECK(verify::clopper_pearson_upper(covered_68, reps, 0.999) < 0.90);
    }
  }
}
