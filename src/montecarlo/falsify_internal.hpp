// Internal to the falsification search (falsify.cpp, falsify_sampling.cpp, falsify_nlopt.cpp): the
// Runner every method talks to the evaluator through, the shared point generators and the methods.
// Not a public header: falsify.hpp is the contract.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <nlopt.h>

#include "quadsim/montecarlo/falsify.hpp"

namespace quadsim::montecarlo::falsify_internal {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// RunRng stream ids of the search (distinct from the sampler's 1..4).
inline constexpr std::uint64_t kStreamUniform = 101;
inline constexpr std::uint64_t kStreamHaltonShift = 102;
inline constexpr std::uint64_t kStreamCrossEntropy = 103;

/// The evaluations of one search: hands batches to the evaluator, consumes the values in order,
/// keeps the best, the history and the stop rule. Every method talks to the evaluator through it.
class Runner {
 public:
  Runner(int dim, const BatchEvaluator& f, const SearchOptions& o) : dim_(dim), f_(f), o_(o) {
    r_.history.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(o.budget, 1u << 20)));
  }

  bool done() const { return done_; }
  std::uint64_t remaining() const { return o_.budget - r_.evaluations; }
  int dim() const { return dim_; }
  std::uint64_t submitted() const { return r_.submitted; }

  /// Evaluates up to remaining() of the n points (row-major); returns the values consumed, in order
  /// (fewer than n when the budget ends or a violation stops the search).
  std::vector<PointValue> run(const std::vector<double>& points, std::size_t n) {
    std::vector<PointValue> out;
    if (done_ || n == 0) return out;
    if (o_.stop && o_.stop->load()) {
      stop("interrupted");
      return out;
    }
    n = static_cast<std::size_t>(std::min<std::uint64_t>(n, remaining()));
    std::vector<PointValue> v(n);
    f_(points.data(), n, v.data());
    r_.submitted += n;
    ++r_.batches;
    for (std::size_t i = 0; i < n && !done_; ++i) {
      PointValue p = v[i];
      if (std::isnan(p.objective)) p.objective = kInf;
      out.push_back(p);
      ++r_.evaluations;
      if (p.counts && (r_.best_evaluation == 0 || p.objective < r_.best_objective)) {
        r_.best_objective = p.objective;
        r_.best_evaluation = r_.evaluations;
        r_.best_point.assign(points.begin() + static_cast<std::ptrdiff_t>(i * dim_),
                             points.begin() + static_cast<std::ptrdiff_t>((i + 1) * dim_));
      }
      r_.history.push_back(r_.best_evaluation ? r_.best_objective : kInf);
      if (p.counts && p.objective < 0.0 && !r_.first_violation) {
        r_.first_violation = r_.evaluations;
        r_.first_violation_batch = r_.batches;
        if (o_.stop_at_violation) stop("violation");
      }
      probe_margin(p);
      if (remaining() == 0) stop("budget");
    }
    if (o_.progress) o_.progress(r_.evaluations, o_.budget);
    return out;
  }

  /// The constant-margin probe (SearchOptions::stop_when_margin_constant) on evaluation r_.evaluations.
  void probe_margin(const PointValue& p) {
    if (r_.evaluations > kMarginProbe) return;
    if (r_.evaluations == 1) probe_value_ = p.objective;
    probe_constant_ = probe_constant_ && p.counts && p.objective == probe_value_;
    if (r_.evaluations < kMarginProbe || !probe_constant_) return;
    r_.margin_constant = true;
    if (o_.stop_when_margin_constant) stop("margin_constant");
  }

  /// One point (the sequential NLopt methods); +inf once the search is done.
  PointValue run_one(const double* x) {
    std::vector<double> p(x, x + dim_);
    const std::vector<PointValue> v = run(p, 1);
    return v.empty() ? PointValue{kInf, false} : v[0];
  }

  void stop(const char* why) {
    if (!done_) r_.stopped = why;
    done_ = true;
  }

  SearchResult finish() {
    if (!done_) r_.stopped = "exhausted";
    return std::move(r_);
  }

 private:
  int dim_;
  const BatchEvaluator& f_;
  const SearchOptions& o_;
  SearchResult r_;
  bool done_ = false;
  double probe_value_ = 0.0;     ///< the first evaluation's objective
  bool probe_constant_ = true;   ///< every evaluation so far counted with probe_value_
};

// ---- the point generators shared by the methods (falsify_sampling.cpp) ---------------------------

/// Point k (0-based, over the whole search) of the uniform stream: a pure function of (seed, k).
void uniform_point(std::uint64_t seed, std::uint64_t k, int dim, double* x);
/// Halton point i (1-based index into the sequence), rotated by `shift` mod 1.
void halton_point(std::uint64_t i, const std::vector<unsigned>& primes, const std::vector<double>& shift, double* x);
/// The seeded Cranley–Patterson rotation of the Halton points: dim uniforms.
std::vector<double> halton_shift(std::uint64_t seed, int dim);

// ---- the methods ------------------------------------------------------------------------------------

/// "uniform", "halton", "ce" (falsify_sampling.cpp).
void run_uniform(Runner& run, std::uint64_t seed);
void run_halton(Runner& run, std::uint64_t seed);
void run_cross_entropy(Runner& run, std::uint64_t seed);

/// The NLopt methods (falsify_nlopt.cpp): "nelder-mead" / "bobyqa" (`alg` from restarted uniform
/// starts), the global ones (`local`: MLSL's local optimiser), and "default".
void run_local(Runner& run, nlopt_algorithm alg, std::uint64_t seed);
void run_global(Runner& run, nlopt_algorithm alg, std::uint64_t seed, nlopt_algorithm local = NLOPT_NUM_ALGORITHMS);
void run_default(Runner& run, std::uint64_t seed, std::size_t start_points, double step, std::size_t parallel_starts = 1);

/// The default method's start size and initial step (measured: run_default in falsify_nlopt.cpp).
inline constexpr std::size_t kDefaultStart = 12;
inline constexpr double kDefaultStep = 0.4;

}  // namespace quadsim::montecarlo::falsify_internal
