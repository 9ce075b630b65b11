// The NLopt methods of the falsification search (falsify.hpp): Nelder–Mead and BOBYQA from restarted
// uniform starts, the global CRS2 / ISRES / ESCH / MLSL restarted with the next seed, and the default
// method (a Halton start, then Subplex, Rowan 1990, from the best starts in turn). NLopt is Debian's
// libnlopt-dev 2.7.1; the glue (finite values, the budget, rethrowing the evaluator's errors) is here.
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "falsify_internal.hpp"

namespace quadsim::montecarlo::falsify_internal {
namespace {

// NLopt's model-based methods need finite values: +inf (nothing judged) and NaN become this, and a
// −inf violation its negative. Margins are O(1..100), far inside.
constexpr double kNloptCap = 1e6;

// The local methods' start (issue 17's baseline): the best of this many uniform points.
constexpr std::size_t kLocalStart = 40;

double nlopt_value(const PointValue& v) {
  return std::isnan(v.objective) ? kNloptCap : std::clamp(v.objective, -kNloptCap, kNloptCap);
}

// NLopt's random numbers (nlopt_srand) are per thread in Debian's build (libnlopt.so has a TLS
// segment) and the search calls nlopt_optimize on its own thread; this lock also serialises the
// seeding and the optimisation where a build keeps them global, so no other search can reseed them.
std::mutex& nlopt_mutex() {
  static std::mutex m;
  return m;
}

struct NloptCall {
  Runner* run;
  nlopt_opt opt;
  std::exception_ptr error;
};

double nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // derivative-free methods only
  auto* c = static_cast<NloptCall*>(data);
  try {
    if (c->run->done()) {
      nlopt_force_stop(c->opt);
      return kNloptCap;
    }
    const double v = nlopt_value(c->run->run_one(x));
    if (c->run->done()) nlopt_force_stop(c->opt);
    return v;
  } catch (...) {
    c->error = std::current_exception();
    nlopt_force_stop(c->opt);
    return kNloptCap;
  }
}

/// Runs NLopt algorithm `alg` from x (in/out) on the unit box until it returns, the budget ends or
/// the runner stops. step > 0 sets the initial step (BOBYQA's initial trust radius); xtol_rel > 0 the
/// relative x tolerance (its convergence test). Rethrows the evaluator's exception.
void nlopt_run(Runner& run, nlopt_algorithm alg, std::vector<double>& x, double step, double xtol_rel,
               std::uint64_t seed, nlopt_algorithm local = NLOPT_NUM_ALGORITHMS) {
  if (run.done()) return;
  const unsigned d = static_cast<unsigned>(run.dim());
  std::lock_guard<std::mutex> lock(nlopt_mutex());
  nlopt_srand(static_cast<unsigned long>(seed));
  nlopt_opt opt = nlopt_create(alg, d);
  if (!opt) throw std::runtime_error("NLopt: cannot create algorithm " + std::string(nlopt_algorithm_name(alg)));
  NloptCall call{&run, opt, nullptr};
  nlopt_opt loc = nullptr;
  nlopt_set_lower_bounds1(opt, 0.0);
  nlopt_set_upper_bounds1(opt, 1.0);
  nlopt_set_min_objective(opt, nlopt_objective, &call);
  nlopt_set_maxeval(opt, static_cast<int>(std::min<std::uint64_t>(run.remaining(), 2'000'000'000)));
  if (xtol_rel > 0) nlopt_set_xtol_rel(opt, xtol_rel);
  if (step > 0) nlopt_set_initial_step1(opt, step);
  if (local != NLOPT_NUM_ALGORITHMS) {
    loc = nlopt_create(local, d);
    nlopt_set_xtol_rel(loc, 1e-4);
    nlopt_set_local_optimizer(opt, loc);
  }
  for (double& v : x) v = std::clamp(v, 0.0, 1.0);
  double f = 0;
  nlopt_optimize(opt, x.data(), &f);  // any return code: the runner has recorded every evaluation
  if (loc) nlopt_destroy(loc);
  nlopt_destroy(opt);
  if (call.error) std::rethrow_exception(call.error);
}

/// The best of n points handed to the runner (by objective; ties: the earlier).
std::vector<double> best_of(const std::vector<double>& pts, const std::vector<PointValue>& v, int d) {
  std::size_t b = 0;
  for (std::size_t i = 1; i < v.size(); ++i)
    if (v[i].objective < v[b].objective) b = i;
  return std::vector<double>(pts.begin() + static_cast<std::ptrdiff_t>(b * d),
                             pts.begin() + static_cast<std::ptrdiff_t>((b + 1) * d));
}

}  // namespace

/// nelder-mead / bobyqa: the best of kLocalStart uniform points, then the NLopt method with its
/// default initial step until it converges (xtol_rel 1e-6); then again from a fresh uniform start.
void run_local(Runner& run, nlopt_algorithm alg, std::uint64_t seed) {
  const int d = run.dim();
  std::uint64_t k = 0, restart = 0;
  while (!run.done()) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kLocalStart, run.remaining()));
    std::vector<double> pts(n * d);
    for (std::size_t i = 0; i < n; ++i) uniform_point(seed, k++, d, &pts[i * d]);
    const std::vector<PointValue> v = run.run(pts, n);
    if (run.done()) break;
    std::vector<double> x = best_of(pts, v, d);
    nlopt_run(run, alg, x, 0.0, 1e-6, seed + restart++);
  }
}

/// The global NLopt methods, restarted with the next seed if they return before the budget.
void run_global(Runner& run, nlopt_algorithm alg, std::uint64_t seed, nlopt_algorithm local) {
  std::uint64_t restart = 0;
  while (!run.done()) {
    const std::uint64_t before = run.submitted();
    std::vector<double> x(run.dim(), 0.5);
    nlopt_run(run, alg, x, 0.0, 0.0, seed + restart++, local);
    if (run.submitted() == before) break;  // it proposes nothing more: exhausted
  }
}

// ---- default --------------------------------------------------------------------------------------

/// The default method: a Halton start of N points (one parallel batch), then NLopt's Subplex (SBPLX,
/// Rowan 1990: Nelder–Mead on a sequence of subspaces) from the start points in turn, best first, with
/// initial step `step` in the unit box, each until it converges (xtol_rel 1e-4); when the starts are
/// used up, the next N Halton points. Measured on the default study (docs/performance.md
/// "Falsification", 10 seeds, flights to the first violation, median): start 12 / step 0.4 took 41.5
/// flights for ‖u_d‖ and 41.5 for q̃0, where BOBYQA from the same start took 82 (step 0.4) and COBYLA
/// 48.5, and smaller steps did worse (BOBYQA step 0.1: 7 of 10 seeds within 500). BOBYQA with the
/// largest step, 0.5, took 36 for every seed alike: it moves a start within its trust radius of a
/// bound onto the bound, so with 0.5 every start becomes a box corner and the seed stops mattering —
/// rejected, a search whose seed does nothing is no randomised search. Large first steps matter because
/// the violations sit on faces of the box (tilt → 180° is Shoemake's u1 → 0, the balls' rims radius u → 1).
// (kDefaultStart, kDefaultStep: falsify_internal.hpp)

void run_default(Runner& run, std::uint64_t seed, std::size_t start_points, double step) {
  const int d = run.dim();
  const std::vector<unsigned> primes = first_primes(d);
  const std::vector<double> shift = halton_shift(seed, d);
  std::uint64_t i = 1, restart = 0;
  while (!run.done()) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(start_points, run.remaining()));
    std::vector<double> pts(n * d);
    for (std::size_t k = 0; k < n; ++k) halton_point(i++, primes, shift, &pts[k * d]);
    const std::vector<PointValue> v = run.run(pts, n);
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return v[a].objective < v[b].objective; });
    for (std::size_t s = 0; s < order.size() && !run.done(); ++s) {
      std::vector<double> x(pts.begin() + static_cast<std::ptrdiff_t>(order[s] * d),
                            pts.begin() + static_cast<std::ptrdiff_t>((order[s] + 1) * d));
      nlopt_run(run, NLOPT_LN_SBPLX, x, step, 1e-4, seed + restart++);
    }
  }
}

}  // namespace quadsim::montecarlo::falsify_internal
