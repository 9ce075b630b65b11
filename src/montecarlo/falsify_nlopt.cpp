// The NLopt methods of the falsification search (falsify.hpp): Nelder–Mead and BOBYQA from restarted
// uniform starts, the global CRS2 / ISRES / ESCH / MLSL restarted with the next seed, and the default
// method (a Halton start, then Subplex, Rowan 1990, from the best starts in turn). NLopt is Debian's
// libnlopt-dev 2.7.1; the glue (finite values, the budget, rethrowing the evaluator's errors) is here.
#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <thread>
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

namespace {

/// K Subplex runs in lockstep (SearchOptions::parallel_starts). nlopt_optimize asks for one point at a
/// time and waits for its value, so each run gets a thread of its own whose objective posts its point
/// and blocks; the calling thread waits until every active run has posted (or returned), flies the
/// posted points as one batch in the runs' order, and hands the values back. A run that returns is
/// replaced by a run from the next start, appended last. Each run's points depend only on its start
/// and its own values, and the batches are formed only when every run has posted, so the sequence of
/// batches does not depend on how the threads are scheduled. SBPLX draws no random numbers, so the
/// runs need neither nlopt_srand nor the lock that serialises the randomised methods.
class LockstepSubplex {
 public:
  LockstepSubplex(Runner& run, double step) : run_(run), step_(step) {}
  LockstepSubplex(const LockstepSubplex&) = delete;
  LockstepSubplex& operator=(const LockstepSubplex&) = delete;
  ~LockstepSubplex() { abandon(); }

  /// Subplex from each start in turn, k at a time, until the starts are used or the runner is done.
  /// Rethrows the evaluator's (or NLopt's) exception after every run has returned.
  void run(const std::vector<std::vector<double>>& starts, std::size_t k) {
    std::size_t next = 0;
    std::exception_ptr error;
    while (true) {
      while (!error && !run_.done() && active_.size() < k && next < starts.size()) launch(starts[next++]);
      if (active_.empty()) break;
      std::unique_lock<std::mutex> lock(m_);
      cv_.wait(lock, [&] {
        return std::all_of(active_.begin(), active_.end(), [](const auto& l) { return l->posted || l->finished; });
      });
      if (std::any_of(active_.begin(), active_.end(), [](const auto& l) { return l->finished; })) {
        lock.unlock();
        reap(error);
        continue;  // refill, then wait for the new runs' first points
      }
      std::vector<double> points;
      for (const auto& l : active_) points.insert(points.end(), l->point.begin(), l->point.end());
      lock.unlock();
      std::vector<PointValue> v;
      if (!error) {
        try {
          v = run_.run(points, active_.size());
        } catch (...) {
          error = std::current_exception();
        }
      }
      lock.lock();
      for (std::size_t i = 0; i < active_.size(); ++i) {
        Lane& l = *active_[i];
        l.value = i < v.size() ? nlopt_value(v[i]) : kNloptCap;
        l.stop = l.stop || i >= v.size() || run_.done() || error;
        l.posted = false;
        l.has_value = true;
      }
      cv_.notify_all();
    }
    if (error) std::rethrow_exception(error);
  }

 private:
  struct Lane {
    LockstepSubplex* owner = nullptr;
    nlopt_opt opt = nullptr;
    std::vector<double> x;      // the start, then NLopt's iterate
    std::vector<double> point;  // the posted point (valid while posted)
    int maxeval = 0;            // the budget left at its launch (the runner ends it sooner)
    double value = 0;
    bool posted = false, has_value = false, stop = false, finished = false;
    std::exception_ptr error;
    std::thread thread;
  };

  static double objective(unsigned n, const double* x, double* grad, void* data) {
    (void)grad;
    Lane& l = *static_cast<Lane*>(data);
    LockstepSubplex& o = *l.owner;
    std::unique_lock<std::mutex> lock(o.m_);
    if (l.stop) {  // stopped: NLopt may still ask once more before it returns
      nlopt_force_stop(l.opt);
      return kNloptCap;
    }
    l.point.assign(x, x + n);
    l.posted = true;
    o.cv_.notify_all();
    o.cv_.wait(lock, [&] { return l.has_value; });
    l.has_value = false;
    if (l.stop) nlopt_force_stop(l.opt);
    return l.value;
  }

  void lane_main(Lane& l) {
    try {
      const unsigned d = static_cast<unsigned>(run_.dim());
      l.opt = nlopt_create(NLOPT_LN_SBPLX, d);
      if (!l.opt) throw std::runtime_error("NLopt: cannot create algorithm SBPLX");
      nlopt_set_lower_bounds1(l.opt, 0.0);
      nlopt_set_upper_bounds1(l.opt, 1.0);
      nlopt_set_min_objective(l.opt, objective, &l);
      nlopt_set_maxeval(l.opt, l.maxeval);
      nlopt_set_xtol_rel(l.opt, 1e-4);
      nlopt_set_initial_step1(l.opt, step_);
      for (double& v : l.x) v = std::clamp(v, 0.0, 1.0);
      double f = 0;
      nlopt_optimize(l.opt, l.x.data(), &f);  // any return code: the runner has recorded every evaluation
    } catch (...) {
      l.error = std::current_exception();
    }
    if (l.opt) nlopt_destroy(l.opt);
    std::lock_guard<std::mutex> lock(m_);
    l.finished = true;
    cv_.notify_all();
  }

  void launch(const std::vector<double>& start) {
    auto l = std::make_unique<Lane>();
    l->owner = this;
    l->x = start;
    l->maxeval = static_cast<int>(std::min<std::uint64_t>(run_.remaining(), 2'000'000'000));
    Lane* p = l.get();
    active_.push_back(std::move(l));
    p->thread = std::thread([this, p] { lane_main(*p); });
  }

  /// Joins the runs that returned and drops them, keeping the others' order; keeps the first error.
  void reap(std::exception_ptr& error) {
    std::vector<std::unique_ptr<Lane>> keep;
    for (auto& l : active_) {
      bool done;
      {
        std::lock_guard<std::mutex> lock(m_);
        done = l->finished;
      }
      if (!done) {
        keep.push_back(std::move(l));
        continue;
      }
      l->thread.join();
      if (l->error && !error) error = l->error;
    }
    active_ = std::move(keep);
  }

  /// Stops and joins every run (the destructor's path when run() did not end normally).
  void abandon() {
    {
      std::lock_guard<std::mutex> lock(m_);
      for (auto& l : active_) {
        l->stop = true;
        l->has_value = true;
        l->value = kNloptCap;
      }
      cv_.notify_all();
    }
    for (auto& l : active_)
      if (l->thread.joinable()) l->thread.join();
    active_.clear();
  }

  Runner& run_;
  double step_;
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<std::unique_ptr<Lane>> active_;
};

}  // namespace

void run_default(Runner& run, std::uint64_t seed, std::size_t start_points, double step, std::size_t parallel_starts) {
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
    if (parallel_starts > 1) {
      std::vector<std::vector<double>> starts;
      for (std::size_t s = 0; s < order.size(); ++s)
        starts.emplace_back(pts.begin() + static_cast<std::ptrdiff_t>(order[s] * d),
                            pts.begin() + static_cast<std::ptrdiff_t>((order[s] + 1) * d));
      LockstepSubplex(run, step).run(starts, parallel_starts);
      continue;
    }
    for (std::size_t s = 0; s < order.size() && !run.done(); ++s) {
      std::vector<double> x(pts.begin() + static_cast<std::ptrdiff_t>(order[s] * d),
                            pts.begin() + static_cast<std::ptrdiff_t>((order[s] + 1) * d));
      nlopt_run(run, NLOPT_LN_SBPLX, x, step, 1e-4, seed + restart++);
    }
  }
}

}  // namespace quadsim::montecarlo::falsify_internal
