// The quantile sketch against exact quantiles: its bound |x̂ − x_(r)| ≤ α|x_(r)| is a guarantee for every
// input, so each check is deterministic (no false-alarm probability): known distributions, adversarial
// inputs (bucket edges, 600 decades, ties, signs, zeros), merges in any order, the JSON form.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include "quadsim/math/rng.hpp"
#include "quadsim/montecarlo/quantile_sketch.hpp"

using quadsim::math::RunRng;
using quadsim::montecarlo::QuantileSketch;

namespace {

const double kQs[] = {0.0, 0.001, 0.01, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.99, 0.999, 1.0};

/// The largest relative error of the sketch's quantiles against the exact x_(⌊q(n−1)⌋), over kQs.
double worst_error(const std::vector<double>& values, double alpha) {
  QuantileSketch s(alpha);
  for (double v : values) s.add(v);
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  double worst = 0.0;
  for (double q : kQs) {
    const double exact = sorted[static_cast<std::size_t>(std::floor(q * double(sorted.size() - 1)))];
    const double err = std::abs(s.quantile(q) - exact);
    worst = std::max(worst, exact == 0 ? (err == 0 ? 0.0 : std::numeric_limits<double>::infinity()) : err / std::abs(exact));
  }
  return worst;
}

std::vector<double> draw(std::size_t n, std::uint64_t seed, const std::function<double(RunRng&)>& f) {
  std::vector<double> v;
  for (std::size_t i = 0; i < n; ++i) {
    RunRng rng(seed, i);
    v.push_back(f(rng));
  }
  return v;
}

}  // namespace

SCENARIO("quantile sketch: within alpha of the exact quantile on known distributions", "[sketch]") {
  for (const double alpha : {0.01, 0.001}) {
    INFO("alpha " << alpha);
    CHECK(worst_error(draw(20000, 1, [](RunRng& r) { return r.uniform(1.0, 1000.0); }), alpha) <= alpha * (1 + 1e-9));
    CHECK(worst_error(draw(20000, 2, [](RunRng& r) { return std::exp(2.0 * r.normal()); }), alpha) <= alpha * (1 + 1e-9));
    CHECK(worst_error(draw(20000, 3, [](RunRng& r) { return r.normal(); }), alpha) <= alpha * (1 + 1e-9));
    CHECK(worst_error(draw(20000, 4, [](RunRng& r) { return -std::log(1.0 - r.uniform()); }), alpha) <= alpha * (1 + 1e-9));
  }
}

SCENARIO("quantile sketch: the bound holds on adversarial inputs", "[sketch]") {
  const double alpha = 0.01, g = (1 + alpha) / (1 - alpha);
  GIVEN("values on the bucket edges gamma^k, where rounding decides the bucket") {
    std::vector<double> v;
    for (int k = -500; k <= 500; ++k) v.push_back(std::pow(g, k));
    CHECK(worst_error(v, alpha) <= alpha * (1 + 1e-9));
  }
  GIVEN("600 decades, both signs and zeros") {
    std::vector<double> v = draw(5000, 5, [](RunRng& r) { return (r.uniform() < 0.5 ? -1 : 1) * std::pow(10.0, r.uniform(-300, 300)); });
    v.insert(v.end(), 300, 0.0);
    CHECK(worst_error(v, alpha) <= alpha * (1 + 1e-9));
  }
  GIVEN("subnormals: counted as 0, an absolute error below the smallest normal number") {
    QuantileSketch s(alpha);
    for (double x : {5e-324, 1e-310, 2e-310}) s.add(x);
    s.add(1.0);
    CHECK(std::abs(s.quantile(0.5) - 1e-310) < std::numeric_limits<double>::min());
  }
  GIVEN("ties: one value 10 000 times, and a two-point mass") {
    CHECK(worst_error(std::vector<double>(10000, 3.7), alpha) == 0.0);  // min = max: exact
    std::vector<double> two(5000, 1.0);
    two.insert(two.end(), 5000, 1e6);
    CHECK(worst_error(two, alpha) <= alpha * (1 + 1e-9));
  }
  GIVEN("non-finite values: counted apart, left out of the quantiles") {
    QuantileSketch s(alpha);
    const double inf = std::numeric_limits<double>::infinity();
    for (double v : {1.0, std::nan(""), inf, 2.0, -inf}) s.add(v);
    CHECK(s.count() == 2);
    CHECK(s.nonfinite() == 3);
    CHECK(s.quantile(1.0) == 2.0);
  }
  THEN("a representative at the bucket's upper edge (a factor (1 + alpha) off) breaks the bound: the check "
       "can see an error of that size (negative control)") {
    std::vector<double> v = draw(20000, 1, [](RunRng& r) { return r.uniform(1.0, 1000.0); });
    std::sort(v.begin(), v.end());
    double worst = 0.0;
    for (double q : kQs) {
      const double exact = v[static_cast<std::size_t>(std::floor(q * double(v.size() - 1)))];
      const double upper_edge = std::pow(g, std::ceil(std::log(exact) / std::log(g)));
      worst = std::max(worst, (upper_edge - exact) / exact);
    }
    CHECK(worst > alpha);
  }
}

SCENARIO("quantile sketch: merges are exact, commutative and associative, and memory does not grow with n", "[sketch]") {
  const std::vector<double> v = draw(30000, 7, [](RunRng& r) { return std::exp(3.0 * r.normal()) - 5.0; });
  QuantileSketch whole(0.01);
  for (double x : v) whole.add(x);
  // Three shards, merged in two orders and two groupings.
  QuantileSketch a(0.01), b(0.01), c(0.01);
  for (std::size_t i = 0; i < v.size(); ++i) (i % 3 == 0 ? a : i % 3 == 1 ? b : c).add(v[i]);
  QuantileSketch abc = a, cba = c, a_bc = a, bc = b;
  abc.merge(b);
  abc.merge(c);
  cba.merge(b);
  cba.merge(a);
  bc.merge(c);
  a_bc.merge(bc);
  CHECK(abc == whole);
  CHECK(cba == whole);
  CHECK(a_bc == whole);
  CHECK(abc.to_json().dump() == whole.to_json().dump());
  AND_THEN("the JSON form reads back to the same sketch, and a malformed one is refused") {
    CHECK(QuantileSketch::from_json(whole.to_json()) == whole);
    nlohmann::json bad = whole.to_json();
    bad["count"] = bad["count"].get<std::uint64_t>() + 1;
    CHECK_THROWS_AS(QuantileSketch::from_json(bad), std::invalid_argument);
    CHECK_THROWS_AS(QuantileSketch::from_json(nlohmann::json::object()), std::invalid_argument);
    QuantileSketch other(0.02);
    CHECK_THROWS_AS(whole.merge(other), std::invalid_argument);
  }
  AND_THEN("10^5 values in [1e-9, 1e9] use at most ln(1e18)/ln(gamma) + 2 buckets") {
    QuantileSketch s(0.01);
    for (double x : draw(100000, 9, [](RunRng& r) { return std::pow(10.0, r.uniform(-9, 9)); })) s.add(x);
    const double g = 1.01 / 0.99;
    CHECK(s.to_json()["positive"].size() <= std::size_t(std::log(1e18) / std::log(g) + 2));
  }
}
