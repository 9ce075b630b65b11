// The flight side of importance sampling (importance.hpp): the claims' margins from the monitor's
// verdicts, the evaluator that flies points of the box on the thread pool (one simulator per worker),
// and the report "quadsim.importance/1" (docs/importance.md) of one CE estimate per claim.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "importance_internal.hpp"
#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/montecarlo/fly_state.hpp"
#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "quadsim/util/json.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo::importance {

using nlohmann::json;
using internal::kInf;
using internal::num;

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
          {"max_weight", e.max_weight},
          {"pareto_k", util::finite_or_null(e.pareto_k)},
          {"pareto_k_tail", e.pareto_k_tail},
          {"pareto_k_reliable", std::isfinite(e.pareto_k) ? json(e.pareto_k < kParetoKReliable) : json(nullptr)},
          {"pareto_k_weights", util::finite_or_null(e.pareto_k_weights)}};
}

/// The flights of one study: a search space and one simulator per worker, shared by the evaluator's copies.
/// fly_each(pts, count, f) flies point j of the batch as f(simulator, initial state, j) on the thread pool.
struct PointPool {
  std::shared_ptr<const verify::CheckedModel> model;
  SearchSpace space;
  unsigned threads;
  const std::atomic<bool>* stop;
  std::vector<std::unique_ptr<verify::CheckedSimulator>> sims;
  explicit PointPool(const FlightStudy& s)
      : model(s.model), space(s.sampler), threads(s.threads ? s.threads : default_thread_count()), stop(s.stop) {}

  template <class Result, class Fly>
  std::vector<Result> fly_each(const std::vector<double>& pts, std::size_t count, const Fly& fly) {
    const std::size_t d = static_cast<std::size_t>(space.dim());
    std::vector<Result> out(count);
    const unsigned workers = static_cast<unsigned>(std::max<std::size_t>(1, std::min<std::size_t>(threads, count)));
    if (sims.size() < workers) sims.resize(workers);
    parallel_for(count, workers, [&](std::size_t j, unsigned worker) {
      if (!sims[worker]) sims[worker] = std::make_unique<verify::CheckedSimulator>(model);  // slot owned by this worker
      out[j] = fly(*sims[worker], to_initial_state(space.at(d ? &pts[j * d] : nullptr)), j);
    }, stop);
    return out;
  }
};

/// Flight records (fly_state) of a batch of points.
struct FlightPool : PointPool {
  using PointPool::PointPool;
  std::vector<RunRecord> fly(const std::vector<double>& pts, std::size_t count) {
    return fly_each<RunRecord>(pts, count, [](verify::CheckedSimulator& sim, const sim::InitialStateConfig& x0,
                                              std::size_t j) { return fly_state(sim, x0, j); });
  }
};

json initial_state_json(const sim::InitialStateConfig& s) {
  return {{"position", util::json_array(s.position_W)},
          {"velocity", util::json_array(s.velocity_W)},
          {"body_rate", util::json_array(s.body_rate_B)},
          {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}};
}

/// Kang's ‖u_d‖ and q̃0 claims are estimated from flight records (record_margin); every other claim of
/// any controller's set, and the generic claims, from the falsify flight's margin (fly_falsify).
bool by_record(const verify::CheckedModel& model, int claim) { return model.monitor_setup() && has_margin(claim); }

/// The falsify flights (fly_falsify) of a batch of points, for one claim of any claim set.
struct ClaimFlightPool : PointPool {
  int claim;
  ClaimFlightPool(const FlightStudy& s, int c) : PointPool(s), claim(c) {}
  std::vector<FalsifyFlight> fly(const std::vector<double>& pts, std::size_t count) {
    return fly_each<FalsifyFlight>(pts, count, [c = claim](verify::CheckedSimulator& sim, const sim::InitialStateConfig& x0,
                                                           std::size_t) { return fly_falsify(sim, x0, c); });
  }
};

/// The evaluator of a claim estimated from falsify flights (by_record false): margin, judged unless +inf,
/// inside Theorem 2's assumptions (FalsifyFlight::inside).
Evaluator claim_evaluator(const FlightStudy& study, int claim) {
  auto pool = std::make_shared<ClaimFlightPool>(study, claim);
  return [pool](const std::vector<double>& pts, std::size_t count, std::vector<PointOutcome>& out) {
    const std::vector<FalsifyFlight> flights = pool->fly(pts, count);
    for (std::size_t j = 0; j < count; ++j)
      out[j] = {flights[j].margin, flights[j].margin != kInf, flights[j].inside()};
  };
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
  const verify::CheckedModel& model = *study.model;
  const std::vector<std::string> claim_names = model.claim_names();
  for (int c : claims)
    if (c < 0 || c >= static_cast<int>(claim_names.size()))
      throw std::invalid_argument("importance_study: claim index " + std::to_string(c) + " is not one of the model's");
  json out_claims = json::object();
  std::size_t total_flights = 0;
  bool inside_violation = false;
  for (int c : claims) {
    CeOptions o = options;
    o.stream = options.stream + static_cast<std::uint64_t>(c);  // one independent estimate per claim
    const bool record = by_record(model, c);
    const std::string claim_name = claim_names[static_cast<std::size_t>(c)];
    const Evaluator ev = record ? flight_evaluator(study, c) : claim_evaluator(study, c);
    const Evaluator logged = [&](const std::vector<double>& pts, std::size_t count, std::vector<PointOutcome>& out) {
      ev(pts, count, out);
      if (progress) {
        std::size_t hits = 0;
        double lo = kInf;
        for (std::size_t j = 0; j < count; ++j) {
          hits += out[j].margin < 0;
          lo = std::min(lo, out[j].margin);
        }
        progress(claim_name + ": " + std::to_string(count) + " flights, " + std::to_string(hits) +
                 " violations, lowest margin " + num(lo));
      }
    };
    const CeResult r = cross_entropy(space.dim(), logged, o);
    const verify::ChecksConfig& checks = record ? model.monitor_setup()->checks : model.checks();
    double thr = record ? (c == verify::kUdBounded ? checks.min_ud_norm : checks.min_qtilde0) : std::nan("");
    const std::string value_key = record ? (c == verify::kUdBounded ? "min_ud_norm" : "min_qtilde0") : "the claim's verdict value";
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
      // Flown once more to report its details (deterministic: the same flight as in the estimate).
      const sim::InitialStateConfig x0 = to_initial_state(space.at(r.worst_point.data()));
      double value = std::nan("");
      std::string status, assumptions;
      if (record) {
        FlightPool pool(FlightStudy{study.model, study.sampler, 1, nullptr});
        const RunRecord rec = pool.fly(r.worst_point, 1).front();
        value = c == verify::kUdBounded ? rec.min_ud_norm : rec.min_qtilde0;
        status = rec.status;
        assumptions = verify::assumptions_name(rec.assumptions);
      } else {
        ClaimFlightPool pool(FlightStudy{study.model, study.sampler, 1, nullptr}, c);
        const FalsifyFlight f = pool.fly(r.worst_point, 1).front();
        value = f.verdict.value;
        thr = f.verdict.threshold;
        status = f.status;
        assumptions = verify::assumptions_name(f.assumptions);
      }
      worst = {{"margin", util::finite_or_null(r.worst.margin)},
               {"value", util::finite_or_null(value)},
               {"threshold", util::finite_or_null(thr)},
               {"violated", r.worst.margin < 0},
               {"status", status},
               {"assumptions", assumptions},
               {"stage", r.worst_stage},
               {"level", r.worst_level < 0 ? json(nullptr) : json(r.worst_level)},
               {"index", r.worst_index},
               {"u", r.worst_point},
               {"initial_state", initial_state_json(x0)}};
    }
    // A counterexample to Theorem 2 only for a claim of its statement (a generic claim is no part of it).
    const bool statement = c < model.own_claim_count() && model.own_claim_in_statement(c) && model.monitor_setup();
    inside_violation = inside_violation || (statement && (r.adaptive_hits_inside > 0 || r.failure_inside.hits > 0));
    out_claims[claim_name] = {
        {"threshold", util::finite_or_null(thr)},
        {"value", value_key},
        {"margin", record ? std::string("(") + value_key + " - threshold) / |threshold|; negative exactly when the monitor's verdict "
                                                            "is fails; a flight that judged nothing (solver failure) has margin "
                                                            "+inf and is never a violation"
                          : std::string("falsify's margin of the claim (docs/falsify.md): negative exactly when its verdict is "
                                        "fails, +inf when not judged (never a violation)")},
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
    if (!record) {  // (Kang's ‖u_d‖ and q̃0 entries keep their keys as they were)
      json& e = out_claims[claim_name];
      e["part_of_statement"] = statement;
      e["inside_means"] = c < model.own_claim_count()
                              ? std::string("inside ") + model.statement_name() + "'s assumptions"
                              : std::string("inside the claim's assumptions: a generic claim has none, so every judged flight");
    }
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
