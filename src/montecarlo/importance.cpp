// Cross-entropy importance sampling of a claim's failure probability — see importance.hpp for the
// estimator, the proposal family and why the estimate is unbiased: the options' check and the multilevel
// CE loop (Rubinstein & Kroese 2004, Alg. 2.3.1) with its final fixed-proposal stage. The proposal and
// the estimates' formulas are importance_proposal.cpp; flights, margins and the report importance_study.cpp.
//
// Written here by hand: the CE loop and the weighted moment fit of the Betas (a few lines each; no
// library offers CE on a box).
#include "quadsim/montecarlo/importance.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "importance_internal.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo::importance {

using internal::kInf;
using internal::num;

namespace {

constexpr int kFinalStageSlot = 63;  // stream offset of the final stage; adaptive levels use 0..62

std::uint64_t stream_id(const CeOptions& o, int slot) {
  return kStreamImportance + 64 * o.stream + static_cast<std::uint64_t>(slot);
}

}  // namespace

void validate(const CeOptions& o) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (o.level_size < 10) fail("level_size must be >= 10 (got " + std::to_string(o.level_size) + ")");
  if (o.final_size < 2) fail("final_size must be >= 2 (got " + std::to_string(o.final_size) + ")");
  if (!(o.rho > 0.0 && o.rho <= 0.5)) fail("rho must be in (0, 0.5] (got " + num(o.rho) + ")");
  if (!(o.defensive > 0.0 && o.defensive <= 1.0)) fail("defensive must be in (0, 1] (got " + num(o.defensive) + ")");
  if (!(o.smoothing > 0.0 && o.smoothing <= 1.0)) fail("smoothing must be in (0, 1] (got " + num(o.smoothing) + ")");
  if (o.max_levels < 0 || o.max_levels >= kFinalStageSlot)
    fail("max_levels must be in [0, " + std::to_string(kFinalStageSlot - 1) + "] (got " + std::to_string(o.max_levels) + ")");
  if (o.stream >= (std::uint64_t{1} << 40)) fail("stream must be < 2^40");
  if (!(o.inflation >= 1.0 && o.inflation <= 100.0)) fail("inflation must be in [1, 100] (got " + num(o.inflation) + ")");
  if (o.refine_levels < 0) fail("refine_levels must be >= 0 (got " + std::to_string(o.refine_levels) + ")");
}

CeResult cross_entropy(int dim, const Evaluator& evaluate, const CeOptions& o) {
  validate(o);
  if (dim < 1) throw std::invalid_argument("cross_entropy: dim must be >= 1 (got " + std::to_string(dim) + ")");
  const std::size_t d = static_cast<std::size_t>(dim);
  CeResult res;
  res.dim = dim;
  Proposal q = Proposal::uniform(dim, o.defensive);
  std::vector<double> pts;
  std::vector<PointOutcome> out;
  res.worst.margin = kInf;

  // Draws n points of `q` on stream slot `slot` and evaluates them (index order).
  auto stage = [&](const Proposal& prop, int slot, std::size_t n) {
    if (o.stop && o.stop->load()) throw Interrupted();
    pts.assign(n * d, 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      RunRng rng(o.seed, j, stream_id(o, slot));
      prop.sample(rng, &pts[j * d]);
    }
    out.assign(n, PointOutcome{});
    evaluate(pts, n, out);
    if (o.stop && o.stop->load()) throw Interrupted();
    for (std::size_t j = 0; j < n; ++j)
      if (out[j].margin < res.worst.margin) {
        res.worst = out[j];
        res.worst_point.assign(pts.begin() + static_cast<std::ptrdiff_t>(j * d), pts.begin() + static_cast<std::ptrdiff_t>((j + 1) * d));
        res.worst_stage = slot == kFinalStageSlot ? "final" : "adaptive";
        res.worst_level = slot == kFinalStageSlot ? -1 : slot;
        res.worst_index = j;
      }
  };

  std::vector<std::pair<std::vector<double>, double>> hit_pool;  // every violation (u, 1/q_t(u)) of the levels
  int refinements_left = o.refine_levels;
  for (int t = 0; t < o.max_levels; ++t) {
    const std::size_t n = o.level_size;
    stage(q, t, n);
    Level lv;
    lv.level = t;
    lv.points = n;
    lv.proposal = q;
    std::vector<double> margins(n);
    for (std::size_t j = 0; j < n; ++j) {
      margins[j] = out[j].margin;
      lv.hits += out[j].margin < 0;
      lv.not_judged += !out[j].judged;
      res.adaptive_hits_inside += out[j].margin < 0 && out[j].inside;
    }
    res.adaptive_points += n;
    res.adaptive_hits += lv.hits;
    // γ_t: the ⌈ρN⌉-th smallest margin.
    const std::size_t r = static_cast<std::size_t>(std::ceil(o.rho * static_cast<double>(n))) - 1;
    std::nth_element(margins.begin(), margins.begin() + static_cast<std::ptrdiff_t>(r), margins.end());
    double gamma = margins[r];
    if (!(gamma < kInf)) {  // fewer than ⌈ρN⌉ judged points: nothing to adapt to
      lv.gamma = gamma;
      res.levels.push_back(lv);
      break;
    }
    // The failure level: the ρ-quantile is ≤ 0, or already min_failure_elite points violate (then they
    // are the elite, fewer than ⌈ρN⌉: the quantile can stall above 0 when the failure set is not a
    // product region, while its violations already say where it is).
    const bool failure_level = res.reached_failure_level || gamma <= 0 ||
                               (o.min_failure_elite > 0 && lv.hits >= o.min_failure_elite);
    const bool stalled = !failure_level && !res.levels.empty() && !(gamma < res.levels.back().gamma);
    if (failure_level) gamma = 0;
    lv.gamma = gamma;
    // The elite with weights W = f/q_t = 1/q_t(u). At the failure level it is every violation seen at any
    // level so far, each weighted by the proposal it was drawn from (each level's Σ 1[F] W ln q is an
    // unbiased estimate of the same CE objective, so pooling them only adds information).
    std::vector<std::pair<std::vector<double>, double>> elite;
    for (std::size_t j = 0; j < n; ++j) {
      const bool is_hit = out[j].margin < 0;
      const bool in_elite = failure_level ? is_hit : out[j].margin <= gamma;
      if (!is_hit && !in_elite) continue;
      const double qd = q.density(&pts[j * d]);
      const double w = std::isfinite(qd) ? 1.0 / qd : 0.0;
      std::vector<double> u(pts.begin() + static_cast<std::ptrdiff_t>(j * d), pts.begin() + static_cast<std::ptrdiff_t>((j + 1) * d));
      if (is_hit) hit_pool.emplace_back(u, w);
      if (in_elite && !failure_level) elite.emplace_back(std::move(u), w);
    }
    const auto& fit_set = failure_level ? hit_pool : elite;
    lv.elite = fit_set.size();
    double wsum = 0;
    std::vector<double> m(d, 0.0), s2(d, 0.0);
    for (const auto& [u, w] : fit_set) {
      wsum += w;
      for (std::size_t k = 0; k < d; ++k) m[k] += w * u[k];
    }
    if (wsum > 0) {
      for (std::size_t k = 0; k < d; ++k) m[k] /= wsum;
      for (const auto& [u, w] : fit_set)
        for (std::size_t k = 0; k < d; ++k) s2[k] += w * (u[k] - m[k]) * (u[k] - m[k]);
      Proposal next = q;
      for (std::size_t k = 0; k < d; ++k) {
        // Inflated variance κ s², and never broader than the uniform (ν ≥ 2): see CeOptions::inflation.
        const double var = o.inflation * s2[k] / wsum;
        const double nu = var > 0 ? std::max(2.0, m[k] * (1.0 - m[k]) / var - 1.0) : kMaxShape;
        const double a_hat = std::clamp(m[k] * nu, kMinShape, kMaxShape);
        const double b_hat = std::clamp((1.0 - m[k]) * nu, kMinShape, kMaxShape);
        next.a[k] = o.smoothing * a_hat + (1.0 - o.smoothing) * q.a[k];
        next.b[k] = o.smoothing * b_hat + (1.0 - o.smoothing) * q.b[k];
      }
      q = next;
    }
    res.levels.push_back(lv);
    if (failure_level) {
      res.reached_failure_level = true;
      if (refinements_left-- == 0) break;  // else one more level, fitted to the hits pooled so far
      continue;
    }
    if (stalled) {  // γ did not decrease: more levels of this family would not get closer
      res.stalled = true;
      break;
    }
  }

  // Final stage: N_final fresh points from the fixed q.
  res.final_proposal = q;
  const std::size_t n = o.final_size;
  stage(q, kFinalStageSlot, n);
  res.final_points = n;
  std::vector<double> y(n, 0.0), y_in(n, 0.0), weights(n, 0.0);
  if (o.keep_samples) {
    res.final_weights.resize(n);
    res.final_hit.resize(n);
    res.final_inside.resize(n);
  }
  for (std::size_t j = 0; j < n; ++j) {
    const double qd = q.density(&pts[j * d]);
    const double w = std::isfinite(qd) ? 1.0 / qd : 0.0;
    const bool hit = out[j].margin < 0;
    weights[j] = w;
    y[j] = hit ? w : 0.0;
    y_in[j] = hit && out[j].inside ? w : 0.0;
    res.final_not_judged += !out[j].judged;
    if (o.keep_samples) {
      res.final_weights[j] = w;
      res.final_hit[j] = hit;
      res.final_inside[j] = out[j].inside;
    }
  }
  res.failure = weighted_estimate(y, o.defensive);
  res.failure_inside = weighted_estimate(y_in, o.defensive);
  res.failure.pareto_k_weights = res.failure_inside.pareto_k_weights = pareto_k_hat(weights).k;
  // A hit of weight 0 (q infinite there; a null set) still counts for the exact bound.
  std::size_t hits = 0, hits_in = 0;
  for (std::size_t j = 0; j < n; ++j) {
    hits += out[j].margin < 0;
    hits_in += out[j].margin < 0 && out[j].inside;
  }
  res.failure.hits = hits;
  res.failure_inside.hits = hits_in;
  res.failure.upper95_exact = std::min(1.0, verify::clopper_pearson_upper(hits, n, 0.95) / o.defensive);
  res.failure_inside.upper95_exact = std::min(1.0, verify::clopper_pearson_upper(hits_in, n, 0.95) / o.defensive);
  return res;
}

}  // namespace quadsim::montecarlo::importance
