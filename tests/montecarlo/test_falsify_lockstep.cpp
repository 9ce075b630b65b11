// The default method's lockstep Subplex (SearchOptions::parallel_starts, falsify_nlopt.cpp): K runs
// share each batch, and each run must be exactly the Subplex run NLopt makes alone from its start.
// The reference runs here call NLopt's C API directly, one point at a time, outside quadsim's search.
#include <catch2/catch.hpp>

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "quadsim/montecarlo/falsify.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"

using namespace quadsim::montecarlo;

namespace {

using Point = std::vector<double>;

// f(u) = ‖u − c‖/r + offset: a cone, negative inside the ball of radius r(1 − offset)... when offset < 0.
struct Cone {
  Point c;
  double r;
  double offset = -1.0;
  unsigned threads = 1;
  std::vector<Point> seen;           // every point submitted, in order
  std::vector<std::size_t> batches;  // every batch's size
  double operator()(const double* u) const {
    double s = 0;
    for (std::size_t j = 0; j < c.size(); ++j) s += (u[j] - c[j]) * (u[j] - c[j]);
    return std::sqrt(s) / r + offset;
  }
  BatchEvaluator evaluator() {
    return [this](const double* p, std::size_t n, PointValue* v) {
      const std::size_t d = c.size();
      batches.push_back(n);
      for (std::size_t i = 0; i < n; ++i) seen.emplace_back(p + i * d, p + (i + 1) * d);
      parallel_for(n, threads, [&](std::size_t i, unsigned) { v[i] = {(*this)(p + i * d), true}; });
    };
  }
};

// NLopt's SBPLX alone from x, with the default method's settings (step 0.4, xtol_rel 1e-4, the box):
// the points it asks for, in order.
std::vector<Point> subplex_alone(const Cone& f, Point x) {
  struct Ctx {
    const Cone* f;
    std::vector<Point> pts;
  } ctx{&f, {}};
  nlopt_opt opt = nlopt_create(NLOPT_LN_SBPLX, static_cast<unsigned>(x.size()));
  nlopt_set_lower_bounds1(opt, 0.0);
  nlopt_set_upper_bounds1(opt, 1.0);
  nlopt_set_min_objective(
      opt,
      [](unsigned n, const double* u, double*, void* data) {
        auto* c = static_cast<Ctx*>(data);
        c->pts.emplace_back(u, u + n);
        return (*c->f)(u);
      },
      &ctx);
  nlopt_set_maxeval(opt, 1'000'000);
  nlopt_set_xtol_rel(opt, 1e-4);
  nlopt_set_initial_step1(opt, 0.4);
  double v = 0;
  nlopt_optimize(opt, x.data(), &v);
  nlopt_destroy(opt);
  return ctx.pts;
}

bool same(const SearchResult& a, const SearchResult& b) {
  return a.evaluations == b.evaluations && a.submitted == b.submitted && a.first_violation == b.first_violation &&
         a.best_evaluation == b.best_evaluation && a.stopped == b.stopped && a.batches == b.batches &&
         a.best_point == b.best_point && a.history.size() == b.history.size() &&
         std::memcmp(a.history.data(), b.history.data(), a.history.size() * sizeof(double)) == 0;
}

}  // namespace

SCENARIO("The lockstep default flies exactly NLopt's own Subplex runs, K points per batch", "[montecarlo][falsify][lockstep]") {
  GIVEN("a 3-D cone without a violation (minimum +0.5) and the reference runs from the 12 Halton starts") {
    const Cone proto{{0.3, 0.65, 0.45}, 0.2, 0.5};
    // The sequential default's first 12 points are its Halton start (one batch).
    Cone probe = proto;
    SearchOptions o;
    o.budget = 12;
    o.seed = 4;
    o.stop_at_violation = false;
    search(3, probe.evaluator(), o);
    REQUIRE(probe.seen.size() == 12);
    const std::vector<Point> halton = probe.seen;
    // Best first, ties to the earlier: the order the method takes its starts in.
    std::vector<std::size_t> order(12);
    for (std::size_t i = 0; i < 12; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return proto(halton[a].data()) < proto(halton[b].data()); });
    std::vector<Point> expected = halton;
    std::vector<Point> sequential = halton;
    for (std::size_t s : order) {
      const std::vector<Point> run = subplex_alone(proto, halton[s]);
      REQUIRE(run.size() > 3);  // every run takes several steps: the lanes really interleave
      expected.insert(expected.end(), run.begin(), run.end());
      sequential.insert(sequential.end(), run.begin(), run.end());
    }
    o.budget = expected.size();  // exactly the first round: 12 starts, all runs to convergence

    WHEN("the sequential default (K = 1) spends that budget") {
      Cone f = proto;
      const SearchResult r = search(3, f.evaluator(), o);
      THEN("it asks for the reference runs' points one after the other, one per batch after the start") {
        CHECK(r.evaluations == expected.size());
        CHECK(f.seen == sequential);
        CHECK(r.batches == 1 + (expected.size() - 12));
      }
    }
    for (const std::size_t k : {2u, 3u, 5u}) {
      WHEN("K = " << k << " runs go in lockstep") {
        Cone f = proto;
        o.parallel_starts = k;
        const SearchResult r = search(3, f.evaluator(), o);
        THEN("it flies the same points as a multiset, in batches of K while K runs are left, in fewer batches") {
          CHECK(r.evaluations == expected.size());
          CHECK(r.stopped == "budget");
          std::vector<Point> got = f.seen, want = expected;
          CHECK(got != sequential);  // interleaved, not one run after another
          std::sort(got.begin(), got.end());
          std::sort(want.begin(), want.end());
          CHECK(got == want);
          REQUIRE(f.batches.size() > 2);
          CHECK(f.batches.front() == 12);
          CHECK(f.batches[1] == k);  // the first lockstep batch: one point of each of the K first runs
          CHECK(*std::max_element(f.batches.begin() + 1, f.batches.end()) == k);
          CHECK(r.batches == f.batches.size());
          CHECK(r.batches < 1 + (expected.size() - 12));
        }
      }
    }
  }
}

SCENARIO("The lockstep default finds violations, keeps the budget and does not depend on threads", "[montecarlo][falsify][lockstep]") {
  GIVEN("the 4-D needle of the search tests (ball radius 0.15, 2.5e-3 of the box)") {
    const Cone proto{{0.2, 0.7, 0.35, 0.6}, 0.15};
    SearchOptions o;
    o.budget = 4000;
    o.seed = 3;
    o.parallel_starts = 4;
    Cone f = proto;
    const SearchResult r = search(4, f.evaluator(), o);
    THEN("it stops at its first violation, a point inside the ball, numbered in batch order") {
      REQUIRE(r.first_violation);
      CHECK(r.stopped == "violation");
      CHECK(r.evaluations == *r.first_violation);
      CHECK(r.best_objective < 0);
      CHECK(proto(r.best_point.data()) == r.best_objective);
      CHECK(f.seen[*r.first_violation - 1] == r.best_point);
      CHECK(r.first_violation_batch == r.batches);
      CHECK(r.submitted >= r.evaluations);
      CHECK(r.submitted == f.seen.size());
    }
    AND_WHEN("it is told to go on with a budget of 300") {
      Cone g = proto;
      o.budget = 300;
      o.stop_at_violation = false;
      const SearchResult b = search(4, g.evaluator(), o);
      THEN("it evaluates exactly 300 points and never submits one more") {
        CHECK(b.evaluations == 300);
        CHECK(b.submitted == 300);
        CHECK(g.seen.size() == 300);
        CHECK(b.stopped == "budget");
        CHECK(b.best_objective < -0.9);  // the runs converge on the apex
      }
    }
    AND_WHEN("the same search runs on 1, 2 and 3 threads, five times each") {
      o.budget = 400;
      o.stop_at_violation = false;
      std::vector<SearchResult> rs;
      for (unsigned t : {1u, 2u, 3u})
        for (int rep = 0; rep < 5; ++rep) {
          Cone h = proto;
          h.threads = t;
          rs.push_back(search(4, h.evaluator(), o));
        }
      THEN("every result is bit-identical") {
        for (const auto& x : rs) CHECK(same(x, rs.front()));
      }
      AND_THEN("another K gives another search") {
        o.parallel_starts = 3;
        Cone h = proto;
        CHECK_FALSE(same(search(4, h.evaluator(), o), rs.front()));
      }
    }
  }
}

SCENARIO("The lockstep default refuses a bad K and passes the evaluator's error on without hanging", "[montecarlo][falsify][lockstep]") {
  Cone f{{0.5, 0.5}, 0.1};
  SearchOptions o;
  o.budget = 100;
  for (const std::size_t bad : {std::size_t{0}, kMaxParallelStarts + 1}) {
    o.parallel_starts = bad;
    CHECK_THROWS_AS(search(2, f.evaluator(), o), std::invalid_argument);
  }
  o.parallel_starts = 3;
  int calls = 0;
  const BatchEvaluator bad = [&](const double*, std::size_t n, PointValue* v) {
    // The Halton start succeeds; the first lockstep batch throws while three runs wait on it.
    if (++calls == 2) throw std::runtime_error("flight exploded");
    for (std::size_t i = 0; i < n; ++i) v[i] = {1.0, true};
  };
  CHECK_THROWS_WITH(search(2, bad, o), "flight exploded");
  CHECK(calls == 2);
}
