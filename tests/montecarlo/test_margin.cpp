// The margin search against failure-probability curves known in closed form: run i fails at x iff its own
// uniform u_i < F(x) (common random numbers: the same u_i at every x), so F is exactly the failure
// probability and x* = F⁻¹(p) the answer. Also the refusals (no crossing, not monotone), the resolution
// limit on a plateau at the level, the budget, interrupts and the confidence accounting.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>

#include "quadsim/math/rng.hpp"
#include "quadsim/montecarlo/margin.hpp"

using namespace quadsim::montecarlo;

namespace {

/// Runs [begin, end) at x, run i failing iff u_i < F(x) with u_i from (seed, i).
MarginOracle curve(std::function<double(double)> F, std::uint64_t seed, std::uint64_t* calls = nullptr) {
  return [F, seed, calls](double x, std::uint64_t begin, std::uint64_t end) {
    if (calls) ++*calls;
    MarginCounts c;
    const double f = F(x);
    for (std::uint64_t i = begin; i < end; ++i) {
      quadsim::math::RunRng rng(seed, i, 7);
      ++c.judged;
      c.failures += rng.uniform() < f;
    }
    return c;
  };
}

}  // namespace

SCENARIO("margin: the bracket covers the known crossing of a linear failure curve in at least the stated 95 %", "[margin]") {
  // F(x) = clamp(10 (x − 0.09), 0, 1) on [0, 0.5], level 0.1: x* = 0.1. 200 seeds; each search's bracket
  // covers x* with probability >= 0.95 by the union bound (in fact nearer 1). False alarm of ">= 180 of
  // 200": P(Bin(200, 0.95) <= 179) = 1.2e-3 at the nominal coverage, smaller at the true one.
  MarginOptions o;
  o.a = 0.0;
  o.b = 0.5;
  o.level = 0.1;
  o.abs_tol = 0.01;
  o.rel_tol = 0.0;
  int covered = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const MarginResult r = find_margin(o, curve([](double x) { return std::clamp(10.0 * (x - 0.09), 0.0, 1.0); }, seed));
    REQUIRE(r.bracket_valid());
    CHECK(r.increasing);
    covered += r.lo <= 0.1 && 0.1 <= r.hi;
    if (r.status == MarginStatus::Found) CHECK(r.hi - r.lo <= 0.01);
    CHECK(int(r.points.size()) <= r.max_points);
    CHECK(r.beta == Approx(0.05 / (r.max_points * margin_looks(o))));
    // Every point's runs are a look's: first_batch · 2^j, at most max_runs.
    for (const MarginPoint& p : r.points) CHECK(p.runs == (o.first_batch << (p.looks - 1)));
  }
  CHECK(covered >= 180);
}

SCENARIO("margin: a decreasing curve on a log scale (a rate-like parameter)", "[margin]") {
  // F(x) = exp(−x/10) on [1, 200], level 0.01: x* = 10 ln 100 = 46.05; F decreases.
  MarginOptions o;
  o.a = 1.0;
  o.b = 200.0;
  o.log_scale = true;
  o.rel_tol = 0.1;
  const double xstar = 10.0 * std::log(100.0);
  int covered = 0;
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const MarginResult r = find_margin(o, curve([](double x) { return std::exp(-x / 10.0); }, seed));
    REQUIRE(r.bracket_valid());
    CHECK_FALSE(r.increasing);
    covered += r.lo <= xstar && xstar <= r.hi;
    if (r.status == MarginStatus::Found) CHECK(r.hi - r.lo <= 0.1 * 0.5 * (r.lo + r.hi));
  }
  CHECK(covered >= 36);  // P(Bin(40, 0.95) <= 35) = 0.048 at the nominal coverage; far less at the true one
}

SCENARIO("margin: a step from 0 to 1 is found to the tolerance, every point decided at its first look", "[margin]") {
  MarginOptions o;
  o.a = 0.0;
  o.b = 1.0;
  o.level = 0.5;
  o.first_batch = 20;
  o.max_runs = 20;
  o.abs_tol = 1e-3;
  o.rel_tol = 0.0;
  const MarginResult r = find_margin(o, curve([](double x) { return x > 0.3 ? 1.0 : 0.0; }, 1));
  REQUIRE(r.status == MarginStatus::Found);
  CHECK(r.lo <= 0.3);
  CHECK(r.hi >= 0.3);
  CHECK(r.hi - r.lo <= 1e-3);
  for (const MarginPoint& p : r.points) CHECK(p.looks == 1);
  CHECK(r.flights == 20 * r.points.size());
}

SCENARIO("margin: refusals name where — no crossing, an undecided end, a non-monotone curve", "[margin]") {
  MarginOptions o;
  o.abs_tol = 0.01;
  o.first_batch = 50;
  o.max_runs = 800;
  GIVEN("a curve below the level everywhere") {
    const MarginResult r = find_margin(o, curve([](double) { return 0.0; }, 3));
    CHECK(r.status == MarginStatus::NoCrossing);
    CHECK(r.reason.find("below") != std::string::npos);
    CHECK(r.points.size() == 2);
  }
  GIVEN("an end exactly at the level (it cannot be decided)") {
    const MarginResult r = find_margin(o, curve([](double x) { return x < 0.5 ? 0.01 : 1.0; }, 3));
    CHECK(r.status == MarginStatus::NoCrossing);
    CHECK(r.reason.find("undecided") != std::string::npos);
  }
  GIVEN("a curve above the level on [0.2, 0.3] and below it on (0.3, 0.8)") {
    o.scan = 3;  // points 0.25, 0.5, 0.75
    const MarginResult r = find_margin(o, curve([](double x) { return (x >= 0.2 && x <= 0.3) || x > 0.8 ? 1.0 : 0.0; }, 3));
    CHECK(r.status == MarginStatus::NotMonotone);
    CHECK(r.reason.find("F(0.25)") != std::string::npos);
    CHECK(r.reason.find("F(0.5)") != std::string::npos);
    CHECK_FALSE(r.bracket_valid());
  }
}

SCENARIO("margin: a plateau at the level ends in 'resolution' with the plateau inside the bracket", "[margin]") {
  // F = 0 below 0.4, = p on [0.4, 0.6], = 1 above: every x in [0.4, 0.6] is a crossing.
  MarginOptions o;
  o.level = 0.05;
  o.abs_tol = 0.02;
  o.rel_tol = 0.0;
  o.first_batch = 50;
  o.max_runs = 400;
  o.max_points = 40;
  const MarginResult r = find_margin(o, curve([](double x) { return x < 0.4 ? 0.0 : x <= 0.6 ? 0.05 : 1.0; }, 5));
  REQUIRE(r.status == MarginStatus::Resolution);
  CHECK(r.lo <= 0.4);
  CHECK(r.hi >= 0.6);
  bool undecided = false;
  for (const MarginPoint& p : r.points) undecided |= p.side == MarginSide::Undecided;
  CHECK(undecided);
}

SCENARIO("margin: the budget, an interrupt, and the validation of the options", "[margin]") {
  MarginOptions o;
  o.abs_tol = 1e-9;
  o.rel_tol = 0.0;
  o.scan = 0;
  o.max_points = 4;
  o.level = 0.5;  // 0 of 20 decides "below" at the first look
  o.first_batch = 20;
  o.max_runs = 20;
  const MarginResult r = find_margin(o, curve([](double x) { return x > 0.3 ? 1.0 : 0.0; }, 1));
  CHECK(r.status == MarginStatus::Budget);
  CHECK(r.points.size() == 4);
  CHECK(r.lo <= 0.3);
  CHECK(r.hi >= 0.3);

  std::atomic<bool> stop{false};
  o.stop = &stop;
  std::uint64_t calls = 0;
  auto inner = curve([](double x) { return x > 0.3 ? 1.0 : 0.0; }, 1, &calls);
  const MarginResult s = find_margin(o, [&](double x, std::uint64_t b, std::uint64_t e) {
    if (calls == 2) stop = true;
    return inner(x, b, e);
  });
  CHECK(s.status == MarginStatus::Interrupted);
  CHECK(calls == 3);

  MarginOptions bad;
  bad.a = 1.0;
  bad.b = 1.0;
  CHECK_THROWS_WITH(find_margin(bad, inner), Catch::Contains("a < b"));
  bad.b = 2.0;
  bad.level = 1.0;
  CHECK_THROWS_WITH(find_margin(bad, inner), Catch::Contains("level"));
  bad.level = 0.5;
  bad.a = -1.0;
  bad.log_scale = true;
  CHECK_THROWS_WITH(find_margin(bad, inner), Catch::Contains("log_scale"));
}

SCENARIO("margin: on a grid the bracket ends at adjacent multiples", "[margin]") {
  MarginOptions o;
  o.level = 0.5;
  o.first_batch = 20;
  o.max_runs = 20;
  o.abs_tol = 1e-6;
  o.rel_tol = 0.0;
  o.grid = 0.05;
  const MarginResult r = find_margin(o, curve([](double x) { return x > 0.33 ? 1.0 : 0.0; }, 2));
  REQUIRE(r.status == MarginStatus::Found);
  CHECK(r.lo == Approx(0.30));
  CHECK(r.hi == Approx(0.35));
  for (const MarginPoint& p : r.points) CHECK(std::abs(p.x / 0.05 - std::round(p.x / 0.05)) < 1e-9);
}
