// Tests for montecarlo/falsify.hpp (the search core, on analytic functions whose minimum is known) and
// montecarlo/falsify_flights.hpp (the claim margin against the monitor's verdict, on real flights).
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/falsify.hpp"
#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"

using namespace quadsim;
using namespace quadsim::montecarlo;

namespace {

// A cone around c: f(u) = ‖u − c‖ / r − 1, negative exactly inside the ball of radius r about c (the
// "violation" region; its minimum −1 is at c). Evaluated on `threads` threads, as the CLI flies.
struct Cone {
  std::vector<double> c;
  double r;
  unsigned threads = 1;
  std::size_t calls = 0, points = 0;
  double operator()(const double* u) const {
    double s = 0;
    for (std::size_t j = 0; j < c.size(); ++j) s += (u[j] - c[j]) * (u[j] - c[j]);
    return std::sqrt(s) / r - 1.0;
  }
  BatchEvaluator evaluator() {
    return [this](const double* p, std::size_t n, PointValue* v) {
      ++calls;
      points += n;
      const std::size_t d = c.size();
      parallel_for(n, threads, [&](std::size_t i, unsigned) { v[i] = {(*this)(p + i * d), true}; });
    };
  }
};

bool same(const SearchResult& a, const SearchResult& b) {
  return a.evaluations == b.evaluations && a.submitted == b.submitted && a.first_violation == b.first_violation &&
         a.best_evaluation == b.best_evaluation && a.stopped == b.stopped && a.best_point.size() == b.best_point.size() &&
         std::memcmp(a.best_point.data(), b.best_point.data(), a.best_point.size() * sizeof(double)) == 0 &&
         a.history.size() == b.history.size() &&
         std::memcmp(a.history.data(), b.history.data(), a.history.size() * sizeof(double)) == 0;
}

}  // namespace

SCENARIO("The Halton pieces are the textbook ones", "[montecarlo][falsify][halton]") {
  THEN("radical inverses in base 2 and 3 mirror the digits (van der Corput)") {
    CHECK(radical_inverse(1, 2) == 0.5);
    CHECK(radical_inverse(2, 2) == 0.25);
    CHECK(radical_inverse(3, 2) == 0.75);
    CHECK(radical_inverse(6, 2) == 0.375);  // 110₂ → 0.011₂
    CHECK(radical_inverse(1, 3) == Approx(1.0 / 3));
    CHECK(radical_inverse(5, 3) == Approx(7.0 / 9));  // 12₃ → 0.21₃ = 2/3 + 1/9
    CHECK(radical_inverse(0, 5) == 0.0);
  }
  THEN("the first primes") {
    CHECK(first_primes(12) == std::vector<unsigned>{2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37});
  }
  THEN("methods are named both ways") {
    for (const auto& m : search_methods()) CHECK(search_method_from(m.name) == m.method);
    CHECK_FALSE(search_method_from("simulated-annealing"));
  }
}

SCENARIO("Every method finds the known violation region of a cone", "[montecarlo][falsify][needle]") {
  // 4-D, ball of radius 0.15 about an interior c: 2.5e-3 of the box, ~400 uniform points to the first hit.
  for (const auto& info : search_methods()) {
    GIVEN("method " << info.name) {
      Cone f{{0.2, 0.7, 0.35, 0.6}, 0.15};
      SearchOptions o;
      o.method = info.method;
      o.budget = 4000;
      o.seed = 3;
      const SearchResult r = search(4, f.evaluator(), o);
      INFO("stopped " << r.stopped << " after " << r.evaluations << ", best " << r.best_objective);
      THEN("it stops at its first violation, a point inside the ball, within the budget") {
        REQUIRE(r.first_violation);
        CHECK(r.stopped == "violation");
        CHECK(r.evaluations == *r.first_violation);
        CHECK(r.best_evaluation == *r.first_violation);
        CHECK(f(r.best_point.data()) == r.best_objective);
        CHECK(r.best_objective < 0);
        CHECK(r.history.size() == r.evaluations);
        CHECK(r.history.back() == r.best_objective);
        for (std::size_t k = 1; k < r.history.size(); ++k) REQUIRE(r.history[k] <= r.history[k - 1]);
        CHECK(r.submitted >= r.evaluations);
        CHECK(f.points == r.submitted);
      }
    }
  }
}

SCENARIO("Search methods spend the budget exactly and descend to the minimum when told to go on", "[montecarlo][falsify]") {
  for (const auto& info : search_methods()) {
    GIVEN("method " << info.name << " with stop_at_violation = false, budget 300") {
      Cone f{{0.25, 0.8, 0.4}, 0.2};
      SearchOptions o;
      o.method = info.method;
      o.budget = 300;
      o.seed = 5;
      o.stop_at_violation = false;
      const SearchResult r = search(3, f.evaluator(), o);
      THEN("it evaluates exactly 300 points (never one more), and its best is its history's last") {
        CHECK(r.evaluations == 300);
        CHECK(r.submitted == 300);
        CHECK(f.points == 300);
        CHECK(r.stopped == "budget");
        CHECK(r.history.size() == 300);
        CHECK(r.history.back() == r.best_objective);
      }
      if (info.method == SearchMethod::Default || info.method == SearchMethod::Bobyqa ||
          info.method == SearchMethod::NelderMead) {
        THEN("a local method converges to the cone's apex") { CHECK(r.best_objective < -0.95); }
      }
    }
  }
}

SCENARIO("A search is a function of its seed, not of the threads", "[montecarlo][falsify][determinism]") {
  for (const SearchMethod m : {SearchMethod::Default, SearchMethod::CrossEntropy, SearchMethod::Uniform, SearchMethod::Crs2}) {
    GIVEN("method " << to_string(m)) {
      SearchOptions o;
      o.method = m;
      o.budget = 400;
      o.seed = 9;
      o.stop_at_violation = false;
      std::vector<SearchResult> r;
      for (unsigned t : {1u, 2u, 3u}) {
        Cone f{{0.1, 0.9, 0.5, 0.3, 0.6}, 0.05, t};
        r.push_back(search(5, f.evaluator(), o));
      }
      THEN("1, 2 and 3 threads give bit-identical results") {
        CHECK(same(r[0], r[1]));
        CHECK(same(r[0], r[2]));
      }
      AND_THEN("another seed gives another search") {
        SearchOptions o2 = o;
        o2.seed = 10;
        Cone f{{0.1, 0.9, 0.5, 0.3, 0.6}, 0.05};
        CHECK_FALSE(same(r[0], search(5, f.evaluator(), o2)));
      }
    }
  }
}

SCENARIO("A search refuses what it cannot do and passes the evaluator's errors on", "[montecarlo][falsify]") {
  Cone f{{0.5}, 0.1};
  SearchOptions o;
  CHECK_THROWS_AS(search(0, f.evaluator(), o), std::invalid_argument);
  o.budget = 0;
  CHECK_THROWS_AS(search(1, f.evaluator(), o), std::invalid_argument);
  o.budget = 10;
  CHECK_THROWS_AS(search(1, BatchEvaluator{}, o), std::invalid_argument);
  for (const SearchMethod m : {SearchMethod::Default, SearchMethod::Uniform, SearchMethod::Isres}) {
    o.method = m;
    const BatchEvaluator bad = [](const double*, std::size_t, PointValue*) { throw std::runtime_error("flight exploded"); };
    CHECK_THROWS_WITH(search(2, bad, o), "flight exploded");
  }
}

SCENARIO("Points that do not count steer the search but are never the best or a violation", "[montecarlo][falsify]") {
  // Objective −1 everywhere, but only points with u0 > 0.5 count (the "inside" half).
  SearchOptions o;
  o.method = SearchMethod::Uniform;
  o.budget = 200;
  o.seed = 2;
  const BatchEvaluator half = [](const double* p, std::size_t n, PointValue* v) {
    for (std::size_t i = 0; i < n; ++i) v[i] = {p[2 * i] > 0.5 ? 1.0 - p[2 * i] : -1.0, p[2 * i] > 0.5};
  };
  o.stop_at_violation = false;
  const SearchResult r = search(2, half, o);
  THEN("the best is the counting point with the least objective and no violation is reported") {
    REQUIRE(r.best_evaluation > 0);
    CHECK(r.best_point[0] > 0.5);
    CHECK_FALSE(r.first_violation);
    CHECK(r.best_objective >= 0.0);
  }
}

SCENARIO("A claim's margin is negative exactly when the monitor says it fails", "[montecarlo][falsify][margin]") {
  const nlohmann::json doc = io::parse_json_text(io::default_config_text());
  io::Config config = io::parse_config(doc, "<embedded default>");
  const MonteCarloConfig mc = io::parse_montecarlo(doc, config.simulation.divergence);
  auto model = std::make_shared<const verify::CheckedModel>(config, config.checks);
  verify::CheckedSimulator simulator(model);
  const verify::ChecksConfig& checks = model->monitor_setup()->checks;
  // 40 flights of the default study, run 9874 (the 10 000-run study's ‖u_d‖ and q̃0 violation) among them.
  std::vector<std::uint64_t> runs{9874};
  for (std::uint64_t i = 0; i < 39; ++i) runs.push_back(i);
  int fails_seen[verify::kClaimCount] = {}, holds_seen[verify::kClaimCount] = {};
  for (const std::uint64_t i : runs) {
    const verify::CheckedFlight f = simulator.fly(initial_state_of(mc, i));
    REQUIRE(f.monitor);
    for (int c = 0; c < verify::kClaimCount; ++c) {
      const verify::Verdict& v = f.monitor->claims[c];
      const double m = claim_margin(*f.monitor, c, checks);
      INFO("run " << i << " claim " << verify::kClaimNames[c] << " margin " << m << " verdict " << verify::to_string(v.outcome));
      REQUIRE((m < 0) == v.fails());
      REQUIRE((m >= 0 && std::isfinite(m)) == v.holds());
      if (!v.judged()) REQUIRE(m == INFINITY);
      fails_seen[c] += v.fails();
      holds_seen[c] += v.holds();
      if (c <= verify::kQtilde0Bounded && v.judged()) REQUIRE(m == Approx((v.value - v.threshold) / v.threshold));
    }
  }
  THEN("both verdicts were met for ‖u_d‖ and q̃0 (run 9874 fails both)") {
    CHECK(fails_seen[verify::kUdBounded] >= 1);
    CHECK(fails_seen[verify::kQtilde0Bounded] >= 1);
    CHECK(holds_seen[verify::kUdBounded] >= 39);
    CHECK(holds_seen[verify::kQtilde0Bounded] >= 39);
  }
  THEN("a claim not judged has margin +inf, never a violation") {
    verify::KangClaimsResult m;  // default: every claim not judged
    for (int c = 0; c < verify::kClaimCount; ++c) CHECK(claim_margin(m, c, checks) == INFINITY);
  }
  THEN("the search objective penalises flights outside the assumptions and never counts them") {
    FalsifyFlight in, out, unknown;
    in.assumptions = verify::Tristate::True;
    in.margin = -0.5;
    out.assumptions = verify::Tristate::False;
    out.margin = -0.9;
    out.omega_tilde0 = 0.3;
    out.omega_tilde0_bound = 0.2;
    unknown.margin = -0.9;
    CHECK(falsify_objective(in, true).objective == -0.5);
    CHECK(falsify_objective(in, true).counts);
    CHECK_FALSE(falsify_objective(out, true).counts);
    CHECK(falsify_objective(out, true).objective == Approx(kOutsidePenalty + 0.5));
    CHECK_FALSE(falsify_objective(unknown, true).counts);
    CHECK(falsify_objective(unknown, true).objective > falsify_objective(out, true).objective);
    CHECK(falsify_objective(out, false).objective == -0.9);
    CHECK(falsify_objective(out, false).counts);
  }
}

SCENARIO("A search on a margin that does not vary stops and says so when asked", "[montecarlo][falsify][margin_constant]") {
  const BatchEvaluator constant = [](const double*, std::size_t n, PointValue* v) {
    for (std::size_t i = 0; i < n; ++i) v[i] = {1.0, true};  // exponential_decay's envelope margin, every flight
  };
  SearchOptions o;
  o.budget = 300;
  for (const SearchMethod m : {SearchMethod::Default, SearchMethod::Uniform, SearchMethod::NelderMead}) {
    INFO(to_string(m));
    o.method = m;
    WHEN("stop_when_margin_constant is on") {
      o.stop_when_margin_constant = true;
      const SearchResult r = search(3, constant, o);
      THEN("it stops after the probe's 12 evaluations with margin_constant") {
        CHECK(r.stopped == "margin_constant");
        CHECK(r.margin_constant);
        CHECK(r.evaluations == kMarginProbe);
      }
    }
    WHEN("it is off (the library default)") {
      o.stop_when_margin_constant = false;
      const SearchResult r = search(3, constant, o);
      THEN("the budget is spent, and the result still says the margin was constant") {
        CHECK(r.evaluations == 300);
        CHECK(r.margin_constant);
      }
    }
  }
  WHEN("negative control: one of the first 12 differs by one ulp") {
    int k = 0;
    const BatchEvaluator almost = [&](const double*, std::size_t n, PointValue* v) {
      for (std::size_t i = 0; i < n; ++i, ++k) v[i] = {k == 7 ? std::nextafter(1.0, 2.0) : 1.0, true};
    };
    o.method = SearchMethod::Uniform;
    o.stop_when_margin_constant = true;
    const SearchResult r = search(3, almost, o);
    THEN("it searches on") {
      CHECK_FALSE(r.margin_constant);
      CHECK(r.evaluations == 300);
    }
  }
  WHEN("negative control: the same value, but a point that does not count (outside, inside-only mode)") {
    int k = 0;
    const BatchEvaluator outside = [&](const double*, std::size_t n, PointValue* v) {
      for (std::size_t i = 0; i < n; ++i, ++k) v[i] = {1.0, k != 3};
    };
    o.method = SearchMethod::Uniform;
    o.stop_when_margin_constant = true;
    const SearchResult r = search(3, outside, o);
    THEN("it searches on") { CHECK_FALSE(r.margin_constant); }
  }
}
