// The search core of `quadsim falsify` — see falsify.hpp for the contract.
#include "quadsim/montecarlo/falsify.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <mutex>
#include <numeric>
#include <stdexcept>

#include "quadsim/montecarlo/rng.hpp"

namespace quadsim::montecarlo {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// RunRng stream ids of the search (distinct from the sampler's 1..4).
constexpr std::uint64_t kStreamUniform = 101;
constexpr std::uint64_t kStreamHaltonShift = 102;
constexpr std::uint64_t kStreamCrossEntropy = 103;

// NLopt's model-based methods need finite values: +inf (nothing judged) and NaN become this, and a
// −inf violation its negative. Margins are O(1..100), far inside.
constexpr double kNloptCap = 1e6;

// The local methods' start (issue 17's baseline): the best of this many uniform points.
constexpr std::size_t kLocalStart = 40;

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
        if (o_.stop_at_violation) stop("violation");
      }
      if (remaining() == 0) stop("budget");
    }
    if (o_.progress) o_.progress(r_.evaluations, o_.budget);
    return out;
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
};

double nlopt_value(const PointValue& v) {
  return std::isnan(v.objective) ? kNloptCap : std::clamp(v.objective, -kNloptCap, kNloptCap);
}

// ---- uniform, Halton ----------------------------------------------------------------------------

/// Point k (0-based, over the whole search) of the uniform stream: a pure function of (seed, k).
void uniform_point(std::uint64_t seed, std::uint64_t k, int dim, double* x) {
  RunRng rng(seed, k, kStreamUniform);
  for (int j = 0; j < dim; ++j) x[j] = rng.uniform();
}

constexpr std::size_t kBatch = 32;  // batch of the sampling methods (not the thread count: determinism)

void run_uniform(Runner& run, std::uint64_t seed) {
  std::uint64_t k = 0;
  while (!run.done()) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, run.remaining()));
    std::vector<double> pts(n * run.dim());
    for (std::size_t i = 0; i < n; ++i) uniform_point(seed, k++, run.dim(), &pts[i * run.dim()]);
    run.run(pts, n);
  }
}

/// Halton point i (1-based index into the sequence), rotated by `shift` mod 1.
void halton_point(std::uint64_t i, const std::vector<unsigned>& primes, const std::vector<double>& shift, double* x) {
  for (std::size_t j = 0; j < primes.size(); ++j) {
    const double h = radical_inverse(i, primes[j]) + shift[j];
    x[j] = h >= 1.0 ? h - 1.0 : h;
  }
}

std::vector<double> halton_shift(std::uint64_t seed, int dim) {
  RunRng rng(seed, 0, kStreamHaltonShift);
  std::vector<double> s(dim);
  for (double& v : s) v = rng.uniform();
  return s;
}

void run_halton(Runner& run, std::uint64_t seed) {
  const std::vector<unsigned> primes = first_primes(run.dim());
  const std::vector<double> shift = halton_shift(seed, run.dim());
  std::uint64_t i = 1;
  while (!run.done()) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kBatch, run.remaining()));
    std::vector<double> pts(n * run.dim());
    for (std::size_t k = 0; k < n; ++k) halton_point(i++, primes, shift, &pts[k * run.dim()]);
    run.run(pts, n);
  }
}

// ---- cross-entropy --------------------------------------------------------------------------------

/// Cross-entropy method (Rubinstein; de Boer et al. 2005) on the box: coordinate j of a candidate is a
/// normal N(μ_j, σ_j) truncated to [0, 1] (exact, by rejection; after 64 misses, clamped — only when
/// the mass inside is below ~1e-30, impossible with μ ∈ [0, 1]). Each generation flies kCePopulation
/// candidates, takes the kCeElite best, and moves (μ, σ) a fraction kCeSmoothing towards the elite's
/// mean and standard deviation, σ floored at kCeMinSigma so the search never freezes.
constexpr std::size_t kCePopulation = 32, kCeElite = 6;
constexpr double kCeSmoothing = 0.7, kCeMinSigma = 0.01;

void run_cross_entropy(Runner& run, std::uint64_t seed) {
  const int d = run.dim();
  std::vector<double> mu(d, 0.5), sigma(d, 0.5);
  std::uint64_t generation = 0;
  while (!run.done()) {
    const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(kCePopulation, run.remaining()));
    std::vector<double> pts(n * d);
    for (std::size_t i = 0; i < n; ++i) {
      RunRng rng(seed, generation * kCePopulation + i, kStreamCrossEntropy);
      for (int j = 0; j < d; ++j) {
        double x = 0.5;
        int tries = 0;
        do x = mu[j] + sigma[j] * rng.normal();
        while ((x < 0.0 || x > 1.0) && ++tries < 64);
        pts[i * d + j] = std::clamp(x, 0.0, 1.0);
      }
    }
    const std::vector<PointValue> v = run.run(pts, n);
    if (run.done()) break;
    std::vector<std::size_t> order(v.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return v[a].objective < v[b].objective; });
    const std::size_t ne = std::min(kCeElite, order.size());
    for (int j = 0; j < d; ++j) {
      double m = 0, s2 = 0;
      for (std::size_t e = 0; e < ne; ++e) m += pts[order[e] * d + j];
      m /= ne;
      for (std::size_t e = 0; e < ne; ++e) s2 += (pts[order[e] * d + j] - m) * (pts[order[e] * d + j] - m);
      const double s = std::sqrt(s2 / ne);
      mu[j] = kCeSmoothing * m + (1 - kCeSmoothing) * mu[j];
      sigma[j] = std::max(kCeMinSigma, kCeSmoothing * s + (1 - kCeSmoothing) * sigma[j]);
    }
    ++generation;
  }
}

// ---- NLopt ----------------------------------------------------------------------------------------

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
void run_global(Runner& run, nlopt_algorithm alg, std::uint64_t seed, nlopt_algorithm local = NLOPT_NUM_ALGORITHMS) {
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
constexpr std::size_t kDefaultStart = 12;
constexpr double kDefaultStep = 0.4;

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

}  // namespace

const std::vector<SearchMethodInfo>& search_methods() {
  static const std::vector<SearchMethodInfo> m = {
      {SearchMethod::Default, "default",
       "Halton start (12 points), then NLopt Subplex (SBPLX) from the best starts in turn (step 0.4)"},
      {SearchMethod::Uniform, "uniform", "independent uniform points: a Monte-Carlo study of the same space"},
      {SearchMethod::Halton, "halton", "the Halton sequence (low discrepancy), shifted mod 1 by the seed"},
      {SearchMethod::CrossEntropy, "ce", "cross-entropy method: truncated normal per coordinate, 32 per generation, 6 elite"},
      {SearchMethod::NelderMead, "nelder-mead", "NLopt Nelder-Mead from the best of 40 uniform points, restarted"},
      {SearchMethod::Bobyqa, "bobyqa", "NLopt BOBYQA from the best of 40 uniform points, restarted"},
      {SearchMethod::Crs2, "crs2", "NLopt CRS2-LM, controlled random search with local mutation (global)"},
      {SearchMethod::Isres, "isres", "NLopt ISRES, stochastic ranking evolution strategy (global)"},
      {SearchMethod::Esch, "esch", "NLopt ESCH, evolutionary algorithm (global)"},
      {SearchMethod::Mlsl, "mlsl", "NLopt MLSL with low-discrepancy starts and BOBYQA locally (global)"},
  };
  return m;
}

const char* to_string(SearchMethod m) {
  for (const auto& i : search_methods())
    if (i.method == m) return i.name;
  return "?";
}

std::optional<SearchMethod> search_method_from(const std::string& name) {
  for (const auto& i : search_methods())
    if (name == i.name) return i.method;
  return std::nullopt;
}

double radical_inverse(std::uint64_t i, unsigned base) {
  if (base < 2) throw std::invalid_argument("radical_inverse: base must be >= 2");
  const double inv = 1.0 / base;
  double f = inv, r = 0.0;
  while (i > 0) {
    r += static_cast<double>(i % base) * f;
    i /= base;
    f *= inv;
  }
  return r;
}

std::vector<unsigned> first_primes(int n) {
  if (n < 0 || n > 64) throw std::invalid_argument("first_primes: n must be in [0, 64]");
  std::vector<unsigned> p;
  for (unsigned c = 2; static_cast<int>(p.size()) < n; ++c) {
    bool prime = true;
    for (unsigned q : p) {
      if (q * q > c) break;
      if (c % q == 0) {
        prime = false;
        break;
      }
    }
    if (prime) p.push_back(c);
  }
  return p;
}

SearchResult search(int dim, const BatchEvaluator& evaluate, const SearchOptions& o) {
  if (dim < 1) throw std::invalid_argument("falsify search: the search space has no coordinate (dim = 0)");
  if (dim > 64) throw std::invalid_argument("falsify search: dim must be <= 64");
  if (o.budget == 0) throw std::invalid_argument("falsify search: budget must be >= 1");
  if (!evaluate) throw std::invalid_argument("falsify search: no evaluator");
  Runner run(dim, evaluate, o);
  switch (o.method) {
    case SearchMethod::Default:
      run_default(run, o.seed, o.start_points ? o.start_points : kDefaultStart, o.local_step > 0 ? o.local_step : kDefaultStep);
      break;
    case SearchMethod::Uniform: run_uniform(run, o.seed); break;
    case SearchMethod::Halton: run_halton(run, o.seed); break;
    case SearchMethod::CrossEntropy: run_cross_entropy(run, o.seed); break;
    case SearchMethod::NelderMead: run_local(run, NLOPT_LN_NELDERMEAD, o.seed); break;
    case SearchMethod::Bobyqa: run_local(run, NLOPT_LN_BOBYQA, o.seed); break;
    case SearchMethod::Crs2: run_global(run, NLOPT_GN_CRS2_LM, o.seed); break;
    case SearchMethod::Isres: run_global(run, NLOPT_GN_ISRES, o.seed); break;
    case SearchMethod::Esch: run_global(run, NLOPT_GN_ESCH, o.seed); break;
    case SearchMethod::Mlsl: run_global(run, NLOPT_G_MLSL_LDS, o.seed, NLOPT_LN_BOBYQA); break;
  }
  return run.finish();
}

}  // namespace quadsim::montecarlo
