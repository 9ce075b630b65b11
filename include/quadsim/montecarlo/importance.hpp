// Rare-event estimates of a claim's failure probability: cross-entropy importance sampling (issue 17).
//
// The question: p = P(a flight from the study's distribution violates claim C). The study's
// distribution is the push-forward of U[0,1]^d under SearchSpace::at (search_space.hpp), so p is the
// integral over the unit box of the indicator 1[margin(u) < 0], with nominal density f ≡ 1 on the box.
// Plain Monte-Carlo needs n ≈ (1 − p)/(p·CV²) flights for a coefficient of variation CV (10⁶ for p = 1e-4
// and CV = 10 %). Importance sampling draws u from a density q concentrated on low margins instead and
// weighs each draw by the likelihood ratio w(u) = f(u)/q(u) = 1/q(u), which keeps the estimate unbiased:
//   p̂ = (1/N) Σ w(u_i) 1[margin(u_i) < 0],   E_q[p̂] = ∫ (1/q) 1[·] q du = p.
//
// The proposal family (Proposal): a defensive mixture of the uniform with independent Betas,
//   q(u) = δ + (1 − δ) ∏_k Beta(u_k; a_k, b_k),   0 < δ ≤ 1,
// so q ≥ δ everywhere and every weight is at most 1/δ: the estimator's variance is finite for any fitted
// Betas (Hesterberg 1995), and a region the Betas miss is still sampled at rate ≥ δ. δ = 1 is plain
// Monte-Carlo.
//
// Cross-entropy (Rubinstein 1999; Rubinstein & Kroese, "The Cross-Entropy Method", 2004, Alg. 2.3.1,
// multilevel): starting from q_0 = U, at level t draw N_level points from q_t, fly them, and let γ_t be
// the ρ-quantile of their margins (the ⌈ρN⌉-th smallest). If γ_t ≤ 0 set γ_t = 0 (the failure level is
// reached: the elite is {margin < 0}), else the elite is {margin ≤ γ_t}. A level with at least
// min_failure_elite violations is the failure level too (elite: the violations), and the levels stop
// when γ_t does not decrease (stalled: the family cannot get closer). At the failure level the fit
// uses every violation seen at any level so far (pooled, each weighted by 1/q of the level that drew
// it), and refine_levels more levels refit it the same way before the final stage. The next Betas are fitted to the
// elite with weights W_i = f/q_t = 1/q_t(u_i) (the CE program argmax_v Σ_elite W_i ln q(u_i; v)). We fit
// each coordinate's Beta by weighted moments (mean m, variance κs² → ν = m(1−m)/(κs²) − 1 ≥ 2, a = mν, b = (1−m)ν;
// κ = CeOptions::inflation guards against degeneracy)
// rather than by the weighted maximum-likelihood the CE program asks for: the MLE of a Beta has no closed
// form, moments are closed-form and robust, and any fitted q keeps the final estimate unbiased (the
// fit only affects its variance). Shapes are clamped to [kMinShape, kMaxShape] and smoothed,
// v_{t+1} = α v̂ + (1 − α) v_t. The levels stop at the failure level or after max_levels.
// The final stage then draws N_final fresh points from the last q (fixed) and estimates p as above; the
// adaptive stage's points are not reused, so the estimate is unbiased whatever the adaptation did.
// Both stages' flights count in the cost.
//
// Standard error: se = s/√N with s² the unbiased sample variance of y_i = w_i 1[·]; CV = se/p̂ (null for
// p̂ = 0). The 95 % interval is the normal one, p̂ ± 1.96 se clipped to [0, 1] — asymptotic, and poor
// when the hits are few (check `ess`, the effective number of hits (Σy)²/Σy²). Because q ≥ δ, an exact
// (conservative) bound is also available whatever q is: P_q(fail) ≥ δ p, and the hits are
// Binomial(N, P_q(fail)), so p ≤ U_CP(k, N)/δ with U_CP the one-sided Clopper–Pearson bound
// (`upper_95_exact`). A tail of the weights that no draw reached shows in neither se nor ess: the
// Pareto k̂ of the y_i (PSIS, pareto_k.hpp) extrapolates it from their largest values (`pareto_k`;
// ≥ 0.7: se and CV unreliable).
//
// Determinism: point j of level t of estimate `stream` is drawn from RunRng(seed, j, kStreamImportance +
// 64·stream + t) (rng.hpp: a pure function of its arguments), points are evaluated in batches and the
// results consumed in index order, so a result depends on (evaluator, options) only, not on threads.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/pareto_k.hpp"
#include "quadsim/montecarlo/rng.hpp"
#include "quadsim/montecarlo/search_space.hpp"

namespace quadsim::montecarlo::importance {

/// RunRng stream base of the importance sampler (distinct from the sampler's kStream* ids 1..4).
inline constexpr std::uint64_t kStreamImportance = 1000;
/// Beta shapes are clamped into [kMinShape, kMaxShape] after each fit (a shape below 1 is a density
/// unbounded at an edge, allowed down to 0.5; the upper clamp bounds how narrow a coordinate can get).
inline constexpr double kMinShape = 0.5;
inline constexpr double kMaxShape = 1e6;

/// The proposal density on [0, 1]^dim: q(u) = δ + (1 − δ) ∏_k Beta(u_k; a_k, b_k) (dimensionless; the
/// nominal density is 1 on the box). Beta densities and quantiles are Boost.Math's.
struct Proposal {
  std::vector<double> a, b;  ///< Beta shapes per coordinate, each in [kMinShape, kMaxShape]
  double defensive = 0.1;    ///< δ ∈ (0, 1]: the uniform's share of the mixture

  /// All Betas Beta(1, 1): q ≡ 1, the nominal density, whatever δ.
  static Proposal uniform(int dim, double defensive);
  int dim() const { return static_cast<int>(a.size()); }
  /// q(u) for u ∈ [0, 1]^dim (dim doubles); +inf where a Beta density is (a shape < 1 at an edge).
  double density(const double* u) const;
  /// One point u of q into `u` (dim doubles): it takes dim + 1 uniforms from `rng`, always (the first
  /// picks the uniform component with probability δ; the others are u itself there, or the Beta
  /// quantiles of them), so the stream's use does not depend on the branch.
  void sample(RunRng& rng, double* u) const;
  /// {"family", "defensive", "coordinates": [{name, a, b, mean}]}; names may be empty (then "u<k>").
  nlohmann::json to_json(const std::vector<std::string>& names = {}) const;
};

/// What the evaluator says about one point: its margin (negative = the claim is violated there; +inf when
/// the flight judged nothing, e.g. a solver failure, which never counts as a violation), whether the
/// claim was judged, and whether the flight was inside Theorem 2's assumptions.
struct PointOutcome {
  double margin = std::numeric_limits<double>::infinity();
  bool judged = true;
  bool inside = false;
};

/// Evaluates `count` points (row-major, count × dim doubles, each in [0, 1]^dim) into out[0..count).
/// Called with up to one level's points at a time; it may evaluate them in parallel, but out[i] must
/// depend on point i only. An exception aborts the estimate (propagated).
using Evaluator = std::function<void(const std::vector<double>& points, std::size_t count, std::vector<PointOutcome>& out)>;

/// Options of cross_entropy().
struct CeOptions {
  std::size_t level_size = 1000;  ///< N_level: points per adaptive level (≥ 10)
  std::size_t final_size = 2000;  ///< N_final: points of the final, fixed-proposal stage (≥ 2)
  double rho = 0.1;               ///< ρ ∈ (0, 0.5]: quantile of the margins that sets each level
  double defensive = 0.1;         ///< δ ∈ (0, 1] of the proposal mixture
  double smoothing = 0.7;         ///< α ∈ (0, 1]: weight of the newly fitted shapes
  /// κ ∈ [1, 100]: each coordinate's Beta is fitted to the elite's weighted mean and κ times its weighted
  /// variance, and never broader than the uniform (ν ≥ 2). Without it (κ = 1) the fit degenerates: the
  /// part of the elite region the current proposal barely samples (e.g. near an edge of the box) is
  /// missing from the sample, the variance comes out too small, the next proposal samples that part even
  /// less, and the final proposal misses part of the failure set — an estimate far too low with a small
  /// CV (seen on the analytic corner event). With κ = 3 an elite uniform on [0, c] gives Beta(1, ≈2/c),
  /// which still samples the edge.
  double inflation = 3.0;
  int max_levels = 10;            ///< adaptive levels at most (≥ 0; 0 = plain Monte-Carlo with N_final)
  /// A level with at least this many violating points is the failure level even if its ρ-quantile is
  /// still > 0 (its elite is then those points); 0 = only the quantile decides (Rubinstein's rule).
  std::size_t min_failure_elite = 0;
  /// Levels after the failure level is reached (each fitted to every violation seen so far, pooled), to
  /// refine the proposal before the final stage; they count against max_levels.
  int refine_levels = 0;
  std::uint64_t seed = 1;
  std::uint64_t stream = 0;       ///< separates the estimates of one seed (e.g. one per claim), < 2^40
  bool keep_samples = false;      ///< keep the final stage's weights and indicators (tests)
  const std::atomic<bool>* stop = nullptr;  ///< checked between batches: throws Interrupted when set
};

/// Thrown by cross_entropy when CeOptions::stop is set between batches.
struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

/// A probability estimate with its uncertainty.
struct Estimate {
  std::size_t n = 0;       ///< points (flights) it is the mean of
  std::size_t hits = 0;    ///< points with the event
  double p = 0;            ///< the estimate
  double se = std::numeric_limits<double>::quiet_NaN();  ///< standard error (NaN for n < 2)
  double cv = std::numeric_limits<double>::quiet_NaN();  ///< se/p (NaN for p = 0)
  double lo95 = 0, hi95 = 1;  ///< 95 % interval (see the rule of each constructor)
  double upper95_exact = 1;   ///< exact one-sided 95 % upper bound (Clopper–Pearson; /δ for weighted)
  double ess = 0;             ///< effective number of hits (Σy)²/Σy² (= hits for unit weights)
  double max_weight = 0;      ///< largest weight of a hit
  /// Pareto k̂ (pareto_k.hpp) of the terms y_i = w_i·1[event_i]: the tail no draw reached, which ess and
  /// max_weight cannot show; ≥ kParetoKReliable: se and CV unreliable. NaN: fewer than kParetoMinTail tail
  /// points, and for binomial_estimate (unit weights have no tail).
  double pareto_k = std::numeric_limits<double>::quiet_NaN();
  std::size_t pareto_k_tail = 0;  ///< tail points pareto_k was fitted to
  /// Pareto k̂ of the raw weights w_i of all N draws (the self-normalised view; set by cross_entropy,
  /// the same for both estimates of a claim); NaN when not computed.
  double pareto_k_weights = std::numeric_limits<double>::quiet_NaN();
};

/// The weighted estimate of p from y_i = w_i·1[event_i], i < N (see the file comment): p̂, se, CV, the
/// normal 95 % interval clipped to [0, 1], the exact bound U_CP(hits, N)/δ (clipped to 1), and the
/// Pareto k̂ of the y_i (pareto_k_weights is left NaN: the raw weights are not among the arguments).
Estimate weighted_estimate(const std::vector<double>& y, double defensive);

/// Plain Monte-Carlo: k of n, p̂ = k/n, se = √(p̂(1 − p̂)/n), CV = se/p̂ = √((1 − p̂)/(k)); the two-sided
/// exact Clopper–Pearson 95 % interval and its one-sided upper bound.
Estimate binomial_estimate(std::uint64_t k, std::uint64_t n);

/// Flights plain Monte-Carlo needs for a coefficient of variation `cv` at probability p:
/// n = (1 − p)/(p·cv²) (from CV² = (1 − p)/(n p)); +inf for p = 0.
double uniform_flights_for_cv(double p, double cv);

/// One adaptive level of cross_entropy.
struct Level {
  int level = 0;             ///< 0-based
  std::size_t points = 0;    ///< N_level
  double gamma = 0;          ///< the level γ_t (0 once the failure level is reached)
  std::size_t elite = 0;     ///< points in the elite ({margin ≤ γ_t}, or {margin < 0} at the failure level)
  std::size_t hits = 0;      ///< points with margin < 0
  std::size_t not_judged = 0;
  Proposal proposal;         ///< the proposal the level's points were drawn from
};

/// The outcome of cross_entropy().
struct CeResult {
  int dim = 0;
  std::vector<Level> levels;
  bool reached_failure_level = false;  ///< some level was the failure level (ρ-quantile ≤ 0 or min_failure_elite hits)
  bool stalled = false;                ///< the levels stopped because γ did not decrease
  Proposal final_proposal;             ///< the fixed q of the final stage
  std::size_t adaptive_points = 0, final_points = 0;
  std::size_t adaptive_hits = 0, adaptive_hits_inside = 0;  ///< violations seen while adapting
  std::size_t final_not_judged = 0;
  Estimate failure;         ///< P(margin < 0) under the nominal distribution
  Estimate failure_inside;  ///< P(margin < 0 and inside the assumptions)
  /// The point with the lowest margin of all points evaluated (both stages), its outcome, its stage
  /// ("adaptive" / "final"), level and index within the level; empty point when nothing was judged.
  std::vector<double> worst_point;
  PointOutcome worst;
  std::string worst_stage;
  int worst_level = -1;
  std::size_t worst_index = 0;
  /// keep_samples only: the final stage's w_i, 1[margin < 0] and inside flags, in draw order.
  std::vector<double> final_weights;
  std::vector<char> final_hit, final_inside;
};

/// Checks `o` (std::invalid_argument naming the field, e.g. "rho must be in (0, 0.5] (got 0.7)").
void validate(const CeOptions& o);

/// The multilevel cross-entropy estimate of P(margin < 0) on [0, 1]^dim (file comment). dim ≥ 1.
CeResult cross_entropy(int dim, const Evaluator& evaluate, const CeOptions& options);

/// The claims with a margin (the others' verdicts are not a single threshold comparison).
bool has_margin(int claim);

/// A claim's margin from the monitor's verdict on it: (value − threshold)/s with s = |threshold| (1 if the
/// threshold is 0 or not finite). It is negative exactly when the outcome is Fails: a failing verdict
/// whose value is NaN (a controller failure) has margin −inf, and the sign is forced to agree with the
/// outcome where rounding could split them (−denorm_min for a fail, 0 for a hold). NotJudged: +inf.
double claim_margin(verify::Outcome outcome, double value, double threshold);

/// The margin of claim `claim` (has_margin) in a flight record, with the model's checks thresholds.
double record_margin(const RunRecord& r, int claim, const verify::ChecksConfig& checks);

/// The flights of an importance-sampling study: the model, its search space, the threads.
struct FlightStudy {
  std::shared_ptr<const verify::CheckedModel> model;
  SamplerParams sampler;
  unsigned threads = 0;  ///< 0: the hardware's cores
  /// Checked before each flight is handed out (parallel_for): once set, the batch ends early and the
  /// estimate throws Interrupted (CeOptions::stop should be the same flag).
  const std::atomic<bool>* stop = nullptr;
};

/// An Evaluator that flies each point (SearchSpace::at, fly_state) on montecarlo::parallel_for, one
/// Simulator per worker, and reports the margin of `claim`. `last_records`, if given, receives the
/// records of the last batch in index order (for the worst point's details).
Evaluator flight_evaluator(const FlightStudy& study, int claim, std::vector<RunRecord>* last_records = nullptr);

/// The report "quadsim.importance/1" (keys in docs/importance.md): one CE estimate per claim
/// (claims: kClaimNames indices with has_margin), with the resolved config, options and the search space.
/// `progress` (may be empty) receives one line per level. Deterministic (no timing, no provenance: the
/// caller adds them). Throws Interrupted if options.stop is set.
nlohmann::json importance_study(const FlightStudy& study, const nlohmann::json& resolved_config,
                                const std::vector<int>& claims, const CeOptions& options,
                                const std::function<void(const std::string&)>& progress = {});

}  // namespace quadsim::montecarlo::importance
