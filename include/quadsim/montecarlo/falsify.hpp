// The search core of `quadsim falsify` (issue 17): minimise a function on the unit box [0, 1]^dim
// with a budget of evaluations, stopping at the first violation (a value < 0) unless asked to go on.
//
// The core knows nothing about flights: it proposes points, a BatchEvaluator turns them into values
// (the CLI flies them on the thread pool; tests use analytic functions). Determinism: every method is
// a function of (dim, seed, budget, options) and of the values returned, consumed in submission order;
// the evaluator may compute a batch in any order on any number of threads, so the result does not
// depend on the thread count. Batch sizes are fixed by the method, never by the threads.
//
// Written here rather than taken from a library, and why:
//  - uniform: counter-based RunRng points (rng.hpp), so point i is the same whatever the batching.
//  - halton: Debian's Boost.Random (1.74) has Sobol, Faure and Niederreiter engines but no Halton, and
//    NLopt's Sobol is internal to MLSL; the radical inverse is a few lines, with a seeded
//    Cranley–Patterson rotation (a uniform shift mod 1) so that seeds differ.
//  - ce: the cross-entropy method is a dozen lines (truncated normal per coordinate); NLopt has none.
//  - default: a design of its own on top of NLopt's Subplex (see falsify.cpp and docs/performance.md).
// Every other method is NLopt's (Debian libnlopt-dev 2.7.1).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace quadsim::montecarlo {

/// The search methods of `quadsim falsify --method`.
enum class SearchMethod {
  Default,       ///< "default": Halton start, then NLopt Subplex from the best points in turn, restarted
  Uniform,       ///< "uniform": independent uniform points (the Monte-Carlo baseline)
  Halton,        ///< "halton": the Halton sequence, randomly shifted by the seed
  CrossEntropy,  ///< "ce": cross-entropy method, a truncated normal per coordinate
  NelderMead,    ///< "nelder-mead": NLopt LN_NELDERMEAD from the best of 40 uniform points, restarted
  Bobyqa,        ///< "bobyqa": NLopt LN_BOBYQA from the best of 40 uniform points, restarted
  Crs2,          ///< "crs2": NLopt GN_CRS2_LM (controlled random search with local mutation)
  Isres,         ///< "isres": NLopt GN_ISRES (improved stochastic ranking evolution strategy)
  Esch,          ///< "esch": NLopt GN_ESCH (evolutionary)
  Mlsl,          ///< "mlsl": NLopt G_MLSL_LDS (multi-level single linkage) with LN_BOBYQA locally
};

/// A method's CLI name and a one-line description.
struct SearchMethodInfo {
  SearchMethod method;
  const char* name;
  const char* description;
};
/// Every method, in --help order.
const std::vector<SearchMethodInfo>& search_methods();
const char* to_string(SearchMethod m);
/// The method named `name` (as search_methods()), or nullopt.
std::optional<SearchMethod> search_method_from(const std::string& name);

/// What the evaluator returns for one point.
struct PointValue {
  /// The value the method minimises. Negative = a violation when `counts`. +inf is allowed (e.g. a
  /// point that says nothing); NaN is treated as +inf.
  double objective = std::numeric_limits<double>::infinity();
  /// Whether this point may be the best one or a violation. false: it steers the search (its objective
  /// should then be penalised by the caller) but is never reported as the best (`--inside-only`:
  /// flights outside Theorem 2's assumptions).
  bool counts = true;
};

/// Evaluates n points, row-major (n × dim doubles in [0, 1]), into values[0 .. n). It is called with
/// consecutive batches: the k-th point submitted over the whole search is evaluation k (1-based), and
/// the search's evaluations are a prefix of the submitted ones (a batch flown past a violation is
/// discarded). values[i] must depend on point i only.
using BatchEvaluator = std::function<void(const double* points, std::size_t n, PointValue* values)>;

/// How a falsification search runs: method, evaluation budget, seed, stopping rule, progress and parallel
/// starts.
struct SearchOptions {
  SearchMethod method = SearchMethod::Default;
  std::uint64_t budget = 500;     ///< evaluations, counted exactly (≥ 1)
  std::uint64_t seed = 1;         ///< every random choice of the method derives from it
  bool stop_at_violation = true;  ///< stop at the first counting point with objective < 0
  /// Optional: checked before each batch; once true no point is submitted any more and the search
  /// ends with stopped == "interrupted" (SIGINT in the CLI).
  const std::atomic<bool>* stop = nullptr;
  /// Optional: called on the calling thread after each batch with (evaluations so far, budget).
  std::function<void(std::uint64_t, std::uint64_t)> progress;
  /// The default method's settings (0: its own, measured in docs/performance.md "Falsification"):
  /// the Halton start's size, and Subplex's initial step in the unit box.
  std::size_t start_points = 0;
  double local_step = 0.0;
  /// The default method's Subplex runs in lockstep (1..kMaxParallelStarts): K runs from the K best
  /// starts at a time, one point of each per batch, so K flights share the thread pool where one run
  /// flies one at a time. 1 (the default) is the sequential method. Each run's points depend only on
  /// its own start and values, so the result does not depend on threads; it does depend on K.
  std::size_t parallel_starts = 1;
  /// Stop with stopped == "margin_constant" when the first kMarginProbe evaluations all count and have the
  /// same objective, bit for bit (a claim whose margin saturates, e.g. exponential_decay's envelope term at
  /// exactly 1 for every decaying flight, or +inf when nothing is judged): there is nothing to search on.
  /// Off by default (the search then spends its budget); `quadsim falsify` turns it on.
  bool stop_when_margin_constant = false;
};

/// The evaluations the constant-margin probe looks at: the default method's Halton start.
inline constexpr std::uint64_t kMarginProbe = 12;

/// The largest SearchOptions::parallel_starts.
inline constexpr std::size_t kMaxParallelStarts = 64;

/// What a search did and found: evaluations used and submitted, the first violation, the best point and
/// its objective, and the best objective after each evaluation.
struct SearchResult {
  std::uint64_t evaluations = 0;                 ///< evaluations used (≤ budget)
  std::uint64_t submitted = 0;                   ///< points handed to the evaluator (≥ evaluations)
  std::optional<std::uint64_t> first_violation;  ///< evaluation number (1-based) of the first violation
  std::uint64_t best_evaluation = 0;             ///< evaluation number of the best counting point (0: none)
  std::vector<double> best_point;                ///< its coordinates (empty: none)
  double best_objective = std::numeric_limits<double>::infinity();
  /// Best counting objective after each evaluation (history[k−1] after evaluation k; +inf before any).
  std::vector<double> history;
  /// Evaluator calls (batches) made, and the one holding the first violation (1-based; 0: none). With
  /// enough threads a batch flies in the time of one flight, so batches measure wall time, machine-free.
  std::uint64_t batches = 0;
  std::uint64_t first_violation_batch = 0;
  /// Why it stopped: "violation", "budget", "interrupted" (options.stop), "margin_constant"
  /// (options.stop_when_margin_constant), or "exhausted" (the method had nothing left to propose).
  std::string stopped;
  /// The first kMarginProbe evaluations all counted with one and the same objective (set whether or not
  /// the search stopped for it; false when fewer were made).
  bool margin_constant = false;
};

/// Minimises on [0, 1]^dim (dim ≥ 1) with options.method. Throws std::invalid_argument for dim < 1,
/// budget 0, parallel_starts outside [1, kMaxParallelStarts] or an evaluator that is empty; rethrows
/// the evaluator's exceptions.
SearchResult search(int dim, const BatchEvaluator& evaluate, const SearchOptions& options);

/// Radical inverse of i in base b (b ≥ 2): the digits of i mirrored about the radix point, in [0, 1).
double radical_inverse(std::uint64_t i, unsigned base);

/// The first n primes (the Halton bases), n ≤ 64.
std::vector<unsigned> first_primes(int n);

}  // namespace quadsim::montecarlo
