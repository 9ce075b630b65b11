// The sampling methods of the falsification search (falsify.hpp): "uniform" (counter-based RunRng
// points), "halton" (the radical-inverse sequence with a seeded Cranley–Patterson rotation) and "ce"
// (the cross-entropy method with a truncated normal per coordinate; Rubinstein 1999, de Boer et al. 2005).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "falsify_internal.hpp"
#include "quadsim/montecarlo/rng.hpp"

namespace quadsim::montecarlo::falsify_internal {

// ---- uniform, Halton ----------------------------------------------------------------------------

/// Point k (0-based, over the whole search) of the uniform stream: a pure function of (seed, k).
void uniform_point(std::uint64_t seed, std::uint64_t k, int dim, double* x) {
  RunRng rng(seed, k, kStreamUniform);
  for (int j = 0; j < dim; ++j) x[j] = rng.uniform();
}

namespace {
constexpr std::size_t kBatch = 32;  // batch of the sampling methods (not the thread count: determinism)
}  // namespace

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
namespace {
constexpr std::size_t kCePopulation = 32, kCeElite = 6;
constexpr double kCeSmoothing = 0.7, kCeMinSigma = 0.01;
}  // namespace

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

}  // namespace quadsim::montecarlo::falsify_internal
