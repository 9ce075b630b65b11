// The search core of `quadsim falsify` — see falsify.hpp for the contract: the method registry, the
// Halton building blocks (radical inverse, primes) and search(), which dispatches to the methods of
// falsify_sampling.cpp (uniform, halton, ce) and falsify_nlopt.cpp (default and NLopt's), all through
// the Runner of falsify_internal.hpp.
#include "quadsim/montecarlo/falsify.hpp"

#include <nlopt.h>

#include <stdexcept>
#include <string>

#include "falsify_internal.hpp"

namespace quadsim::montecarlo {

using namespace falsify_internal;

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
  if (o.parallel_starts < 1 || o.parallel_starts > kMaxParallelStarts)
    throw std::invalid_argument("falsify search: parallel_starts must be in [1, " + std::to_string(kMaxParallelStarts) + "]");
  Runner run(dim, evaluate, o);
  switch (o.method) {
    case SearchMethod::Default:
      run_default(run, o.seed, o.start_points ? o.start_points : kDefaultStart, o.local_step > 0 ? o.local_step : kDefaultStep,
                  o.parallel_starts);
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
