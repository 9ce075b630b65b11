// Cross-entropy importance sampling of a claim's failure probability — see importance.hpp for the
// estimator, the proposal family and why the estimate is unbiased.
//
// Written here by hand: the CE loop and the weighted moment fit of the Betas (a few lines each; no
// library offers CE on a box). Beta densities and quantiles are Boost.Math's; the exact bounds are
// verify::clopper_pearson*.
#include "quadsim/montecarlo/importance.hpp"

#include <algorithm>
#include <boost/math/distributions/beta.hpp>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "quadsim/util/json.hpp"
#include "quadsim/montecarlo/fly_state.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo::importance {

using nlohmann::json;

namespace {

// A Beta density unbounded at an edge (shape < 1 at u = 0 or 1) is +inf there instead of an exception.
using BetaPolicy = boost::math::policies::policy<boost::math::policies::overflow_error<boost::math::policies::ignore_error>>;
using Beta = boost::math::beta_distribution<double, BetaPolicy>;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kFinalStageSlot = 63;  // stream offset of the final stage; adaptive levels use 0..62

std::string num(double x) {
  std::ostringstream os;
  os.precision(6);
  os << x;
  return os.str();
}

std::uint64_t stream_id(const CeOptions& o, int slot) {
  return kStreamImportance + 64 * o.stream + static_cast<std::uint64_t>(slot);
}

json estimate_json(const Estimate& e, const char* interval_rule) {
  return {{"p", e.p},
          {"se", util::finite_or_null(e.se)},
          {"cv", util::finite_or_null(e.cv)},
          {"interval_95", {e.lo95, e.hi95}},
          {"interval_rule", interval_rule},
          {"upper_95_exact", e.upper95_exact},
          {"hits", e.hits},
          {"n", e.n},
          {"ess", e.ess},
          {"max_weight", e.max_weight}};
}

}  // namespace

Proposal Proposal::uniform(int dim, double defensive) {
  Proposal q;
  q.a.assign(static_cast<std::size_t>(dim), 1.0);
  q.b.assign(static_cast<std::size_t>(dim), 1.0);
  q.defensive = defensive;
  return q;
}

double Proposal::density(const double* u) const {
  double prod = 1.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    if (a[k] == 1.0 && b[k] == 1.0) continue;  // exactly 1 on [0, 1]
    prod *= boost::math::pdf(Beta(a[k], b[k]), std::clamp(u[k], 0.0, 1.0));
  }
  return defensive + (1.0 - defensive) * prod;
}

void Proposal::sample(RunRng& rng, double* u) const {
  const bool from_uniform = rng.uniform() < defensive;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double v = rng.uniform();
    u[k] = from_uniform || (a[k] == 1.0 && b[k] == 1.0) ? v : boost::math::quantile(Beta(a[k], b[k]), v);
  }
}

json Proposal::to_json(const std::vector<std::string>& names) const {
  json coords = json::array();
  for (std::size_t k = 0; k < a.size(); ++k)
    coords.push_back({{"name", k < names.size() ? names[k] : "u" + std::to_string(k)},
                      {"a", a[k]},
                      {"b", b[k]},
                      {"mean", a[k] / (a[k] + b[k])}});
  return {{"family", "defensive mixture: q(u) = delta + (1 - delta) * prod_k Beta(u_k; a_k, b_k) on [0,1]^dim"},
          {"defensive", defensive},
          {"coordinates", coords}};
}

Estimate weighted_estimate(const std::vector<double>& y, double defensive) {
  Estimate e;
  e.n = y.size();
  if (e.n == 0) return e;
  double sum = 0, sum_sq = 0;
  for (double v : y) {
    sum += v;
    sum_sq += v * v;
    if (v > 0) {
      ++e.hits;
      e.max_weight = std::max(e.max_weight, v);
    }
  }
  e.p = sum / static_cast<double>(e.n);
  if (e.n >= 2) {
    double ss = 0;  // two-pass variance
    for (double v : y) ss += (v - e.p) * (v - e.p);
    e.se = std::sqrt(ss / static_cast<double>(e.n - 1) / static_cast<double>(e.n));
    e.cv = e.p > 0 ? e.se / e.p : std::nan("");
    e.lo95 = std::max(0.0, e.p - 1.959963984540054 * e.se);
    e.hi95 = std::min(1.0, e.p + 1.959963984540054 * e.se);
  }
  e.ess = sum_sq > 0 ? sum * sum / sum_sq : 0.0;
  e.upper95_exact = std::min(1.0, verify::clopper_pearson_upper(e.hits, e.n, 0.95) / defensive);
  return e;
}

Estimate binomial_estimate(std::uint64_t k, std::uint64_t n) {
  Estimate e;
  e.n = n;
  e.hits = k;
  if (n == 0) return e;
  e.p = static_cast<double>(k) / static_cast<double>(n);
  e.se = std::sqrt(e.p * (1.0 - e.p) / static_cast<double>(n));
  e.cv = e.p > 0 ? e.se / e.p : std::nan("");
  const verify::Interval ci = verify::clopper_pearson(k, n, 0.95);
  e.lo95 = ci.lo;
  e.hi95 = ci.hi;
  e.upper95_exact = verify::clopper_pearson_upper(k, n, 0.95);
  e.ess = static_cast<double>(k);
  e.max_weight = k > 0 ? 1.0 : 0.0;
  return e;
}

double uniform_flights_for_cv(double p, double cv) {
  if (!(p > 0)) return kInf;
  return (1.0 - p) / (p * cv * cv);
}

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
  std::vector<double> y(n, 0.0), y_in(n, 0.0);
  if (o.keep_samples) {
    res.final_weights.resize(n);
    res.final_hit.resize(n);
    res.final_inside.resize(n);
  }
  for (std::size_t j = 0; j < n; ++j) {
    const double qd = q.density(&pts[j * d]);
    const double w = std::isfinite(qd) ? 1.0 / qd : 0.0;
    const bool hit = out[j].margin < 0;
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

bool has_margin(int claim) { return claim == verify::kUdBounded || claim == verify::kQtilde0Bounded; }

double claim_margin(verify::Outcome outcome, double value, double threshold) {
  if (outcome == verify::Outcome::NotJudged) return kInf;
  const double s = std::isfinite(threshold) && threshold != 0.0 ? std::abs(threshold) : 1.0;
  const double m = (value - threshold) / s;
  if (outcome == verify::Outcome::Fails) {
    if (std::isnan(m)) return -kInf;
    return m < 0 ? m : -std::numeric_limits<double>::denorm_min();
  }
  return m >= 0 ? m : 0.0;  // Holds (NaN cannot hold: the monitor's test is value >= threshold)
}

double record_margin(const RunRecord& r, int claim, const verify::ChecksConfig& checks) {
  switch (claim) {
    case verify::kUdBounded: return claim_margin(r.claim[claim], r.min_ud_norm, checks.min_ud_norm);
    case verify::kQtilde0Bounded: return claim_margin(r.claim[claim], r.min_qtilde0, checks.min_qtilde0);
    default:
      throw std::invalid_argument(std::string("claim ") + (claim >= 0 && claim < verify::kClaimCount ? verify::kClaimNames[claim] : "?") +
                                  " has no margin: its verdict is not one threshold comparison");
  }
}

namespace {

/// The flights of one study: a search space and one simulator per worker, shared by the evaluator's copies.
struct FlightPool {
  std::shared_ptr<const verify::CheckedModel> model;
  SearchSpace space;
  unsigned threads;
  const std::atomic<bool>* stop;
  std::vector<std::unique_ptr<verify::CheckedSimulator>> sims;
  FlightPool(const FlightStudy& s)
      : model(s.model), space(s.sampler), threads(s.threads ? s.threads : default_thread_count()), stop(s.stop) {}

  std::vector<RunRecord> fly(const std::vector<double>& pts, std::size_t count) {
    const std::size_t d = static_cast<std::size_t>(space.dim());
    std::vector<RunRecord> recs(count);
    const unsigned workers = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, count)));
    if (sims.size() < workers) sims.resize(workers);
    parallel_for(count, workers, [&](std::size_t j, unsigned worker) {
      if (!sims[worker]) sims[worker] = std::make_unique<verify::CheckedSimulator>(model);  // slot owned by this worker
      recs[j] = fly_state(*sims[worker], to_initial_state(space.at(d ? &pts[j * d] : nullptr)), j);
    }, stop);
    return recs;
  }
};

json initial_state_json(const sim::InitialStateConfig& s) {
  return {{"position", util::json_array(s.position_W)},
          {"velocity", util::json_array(s.velocity_W)},
          {"body_rate", util::json_array(s.body_rate_B)},
          {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}};
}

const char* assumptions_name(verify::Tristate t) {
  return t == verify::Tristate::True ? "inside" : t == verify::Tristate::False ? "outside" : "unknown";
}

}  // namespace

Evaluator flight_evaluator(const FlightStudy& study, int claim, std::vector<RunRecord>* last_records) {
  if (!has_margin(claim)) record_margin(RunRecord{}, claim, verify::ChecksConfig{});  // throws, naming it
  if (!study.model || !study.model->monitor_setup())
    throw std::invalid_argument("flight_evaluator: the model has no monitor (the claims need the kang controller)");
  auto pool = std::make_shared<FlightPool>(study);
  const verify::ChecksConfig checks = study.model->monitor_setup()->checks;
  return [pool, claim, checks, last_records](const std::vector<double>& pts, std::size_t count, std::vector<PointOutcome>& out) {
    std::vector<RunRecord> recs = pool->fly(pts, count);
    for (std::size_t j = 0; j < count; ++j)
      out[j] = {record_margin(recs[j], claim, checks), recs[j].claim[claim] != verify::Outcome::NotJudged, recs[j].inside()};
    if (last_records) *last_records = std::move(recs);
  };
}

json importance_study(const FlightStudy& study, const json& resolved, const std::vector<int>& claims,
                      const CeOptions& options, const std::function<void(const std::string&)>& progress) {
  validate(options);
  if (claims.empty()) throw std::invalid_argument("importance_study: no claim to estimate");
  const SearchSpace space(study.sampler);
  if (space.dim() < 1)
    throw std::invalid_argument("the study samples nothing (montecarlo.* fixes every quantity): no distribution to estimate under");
  const std::vector<std::string> names = space.coordinate_names();
  const verify::ChecksConfig checks = study.model->monitor_setup()->checks;
  json out_claims = json::object();
  std::size_t total_flights = 0;
  bool inside_violation = false;
  for (int c : claims) {
    CeOptions o = options;
    o.stream = options.stream + static_cast<std::uint64_t>(c);  // one independent estimate per claim
    const Evaluator ev = flight_evaluator(study, c);
    const Evaluator logged = [&, c](const std::vector<double>& pts, std::size_t count, std::vector<PointOutcome>& out) {
      ev(pts, count, out);
      if (progress) {
        std::size_t hits = 0;
        double lo = kInf;
        for (std::size_t j = 0; j < count; ++j) {
          hits += out[j].margin < 0;
          lo = std::min(lo, out[j].margin);
        }
        progress(std::string(verify::kClaimNames[c]) + ": " + std::to_string(count) + " flights, " + std::to_string(hits) +
                 " violations, lowest margin " + num(lo));
      }
    };
    const CeResult r = cross_entropy(space.dim(), logged, o);
    const double thr = c == verify::kUdBounded ? checks.min_ud_norm : checks.min_qtilde0;
    const char* value_key = c == verify::kUdBounded ? "min_ud_norm" : "min_qtilde0";
    json levels = json::array();
    for (const Level& lv : r.levels)
      levels.push_back({{"level", lv.level},
                        {"flights", lv.points},
                        {"gamma", util::finite_or_null(lv.gamma)},
                        {"elite", lv.elite},
                        {"violations", lv.hits},
                        {"not_judged", lv.not_judged},
                        {"proposal", {{"a", lv.proposal.a}, {"b", lv.proposal.b}}}});
    const char* rule = "normal: p +- 1.96 se, clipped to [0, 1] (asymptotic; see ess)";
    json est = estimate_json(r.failure, rule);
    json est_in = estimate_json(r.failure_inside, rule);
    const std::size_t flights = r.adaptive_points + r.final_points;
    total_flights += flights;
    // Flights to CV 10 %: the IS estimate's relative variance per final flight is N_final·CV², so the
    // final stage needs N_final·(CV/0.1)² flights, plus the adaptive stage; plain MC needs (1 − p)/(p·0.01).
    json for_cv = {{"target_cv", 0.1},
                   {"rule", "importance: adaptive + final * (cv / 0.1)^2; uniform: (1 - p) / (p * 0.1^2), both at this p"}};
    if (std::isfinite(r.failure.cv) && r.failure.p > 0) {
      const double is_n = static_cast<double>(r.adaptive_points) +
                          std::ceil(static_cast<double>(r.final_points) * (r.failure.cv / 0.1) * (r.failure.cv / 0.1));
      const double un = uniform_flights_for_cv(r.failure.p, 0.1);
      for_cv["importance"] = is_n;
      for_cv["uniform"] = std::ceil(un);
      for_cv["ratio"] = un / is_n;
    } else {
      for_cv["importance"] = nullptr;
      for_cv["uniform"] = nullptr;
      for_cv["ratio"] = nullptr;
    }
    json worst = nullptr;
    if (!r.worst_point.empty()) {
      // Flown once more to report its details (deterministic: the same record as in the estimate).
      FlightPool pool(FlightStudy{study.model, study.sampler, 1, nullptr});
      const sim::InitialStateConfig x0 = to_initial_state(space.at(r.worst_point.data()));
      const RunRecord rec = pool.fly(r.worst_point, 1).front();
      worst = {{"margin", util::finite_or_null(r.worst.margin)},
               {"value", util::finite_or_null(c == verify::kUdBounded ? rec.min_ud_norm : rec.min_qtilde0)},
               {"threshold", thr},
               {"violated", r.worst.margin < 0},
               {"status", rec.status},
               {"assumptions", assumptions_name(rec.assumptions)},
               {"stage", r.worst_stage},
               {"level", r.worst_level < 0 ? json(nullptr) : json(r.worst_level)},
               {"index", r.worst_index},
               {"u", r.worst_point},
               {"initial_state", initial_state_json(x0)}};
    }
    inside_violation = inside_violation || r.adaptive_hits_inside > 0 || r.failure_inside.hits > 0;
    out_claims[verify::kClaimNames[c]] = {
        {"threshold", thr},
        {"value", value_key},
        {"margin", std::string("(") + value_key + " - threshold) / |threshold|; negative exactly when the monitor's verdict is fails; "
                   "a flight that judged nothing (solver failure) has margin +inf and is never a violation"},
        {"failure_probability", est},
        {"failure_probability_inside", est_in},
        {"flights", {{"adaptive", r.adaptive_points}, {"final", r.final_points}, {"total", flights}, {"not_judged_final", r.final_not_judged}}},
        {"violations_seen", {{"adaptive", r.adaptive_hits}, {"adaptive_inside", r.adaptive_hits_inside},
                             {"final", r.failure.hits}, {"final_inside", r.failure_inside.hits}}},
        {"reached_failure_level", r.reached_failure_level},
        {"stalled", r.stalled},
        {"levels", levels},
        {"proposal", r.final_proposal.to_json(names)},
        {"flights_for_cv", for_cv},
        {"worst", worst}};
  }
  json opts = {{"level_size", options.level_size}, {"final_size", options.final_size}, {"rho", options.rho},
               {"defensive", options.defensive}, {"smoothing", options.smoothing}, {"inflation", options.inflation}, {"max_levels", options.max_levels},
               {"min_failure_elite", options.min_failure_elite}, {"refine_levels", options.refine_levels},
               {"seed", options.seed}};
  return {{"schema", "quadsim.importance/1"},
          {"method", "cross_entropy"},
          {"estimates", "P(claim violated) under the study's distribution of initial states (montecarlo.*), all runs; "
                        "failure_probability_inside: violated and inside Theorem 2's assumptions"},
          {"config", resolved},
          {"config_hash", config_hash(resolved)},
          {"seed", options.seed},
          {"options", opts},
          {"search_space", {{"dim", space.dim()}, {"coordinates", names},
                            {"nominal", "uniform on [0,1]^dim, pushed forward to the study's distribution (search_space.hpp)"}}},
          {"claims", out_claims},
          {"flights", total_flights},
          {"violation_inside_found", inside_violation}};
}

}  // namespace quadsim::montecarlo::importance
