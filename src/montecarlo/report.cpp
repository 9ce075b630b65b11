// The Monte-Carlo report (schema quadsim.montecarlo/2): aggregation of the run records, in index order.
#include "quadsim/montecarlo/batch.hpp"
#include "report_columns.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>

#include "quadsim/util/json.hpp"
#include "quadsim/verify/assumptions.hpp"
#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo {

using nlohmann::json;
using namespace report_detail;

json to_json(const MonteCarloConfig& mc) {
  const SamplerParams& s = mc.sampler;
  const char* d = s.attitude == AttitudeDistribution::UniformSO3    ? "uniform"
                  : s.attitude == AttitudeDistribution::TiltLimited ? "tilt_limited"
                                                                    : "fixed";
  json att = {{"distribution", d}};
  if (s.attitude == AttitudeDistribution::TiltLimited) att["max_tilt_deg"] = s.max_tilt_deg;
  if (s.attitude == AttitudeDistribution::Fixed)
    att["quaternion"] = {s.fixed_attitude.w(), s.fixed_attitude.x(), s.fixed_attitude.y(), s.fixed_attitude.z()};
  return {{"n", mc.n},
          {"seed", mc.seed},
          {"attitude", att},
          {"position_min", util::json_array(s.position_min)},
          {"position_max", util::json_array(s.position_max)},
          {"velocity_radius", s.velocity_radius},
          {"body_rate_radius", s.body_rate_radius},
          {"worst_runs", mc.worst_runs}};
}

std::string config_hash(const json& resolved) {
  const std::string s = resolved.dump();
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

json distribution(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return {{"count", 0}};
  std::sort(v.begin(), v.end());
  auto pct = [&](double p) {  // nearest rank
    const std::size_t k = static_cast<std::size_t>(std::ceil(p / 100.0 * v.size()));
    return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
  };
  return {{"count", v.size()}, {"min", v.front()}, {"p1", pct(1)},  {"p5", pct(5)},
          {"median", pct(50)}, {"p95", pct(95)},   {"max", v.back()}};
}

namespace {

/// Whether `name` is one of the comma-separated names of `list`.
bool has_name(const std::string& list, const std::string& name) {
  std::size_t pos = 0;
  while (pos <= list.size()) {
    const std::size_t end = std::min(list.find(',', pos), list.size());
    if (list.compare(pos, end - pos, name) == 0) return true;
    pos = end + 1;
  }
  return false;
}

/// A final error of `converged` by its name (verify's FinalErrorCheck names): the record's field and
/// the checks' threshold.
struct FinalError {
  const char* name;
  double RunRecord::*field;
  double verify::ChecksConfig::*threshold;
};
constexpr FinalError kFinalErrors[] = {
    {"position_error", &RunRecord::position_error, &verify::ChecksConfig::converged_position},
    {"velocity_error", &RunRecord::velocity_error, &verify::ChecksConfig::converged_velocity},
    {"attitude_error_deg", &RunRecord::attitude_error_deg, &verify::ChecksConfig::converged_attitude_deg},
    {"body_rate_error", &RunRecord::body_rate_error, &verify::ChecksConfig::converged_body_rate}};
const FinalError* final_error(const std::string& name) {
  for (const FinalError& e : kFinalErrors)
    if (name == e.name) return &e;
  return nullptr;
}

json initial_state_json(const MonteCarloConfig& mc, std::uint64_t index) {
  const sim::InitialStateConfig s = initial_state_of(mc, index);
  return {{"position", util::json_array(s.position_W)},
          {"velocity", util::json_array(s.velocity_W)},
          {"body_rate", util::json_array(s.body_rate_B)},
          {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}};
}

/// Runs per Theorem 2 assumption (report order, zeros included): outside_by_assumption counts the runs
/// for which it is known false, unknown_by_assumption those for which it could not be evaluated. A run can
/// fail several, so the counts may add up to more than `outside`. Rebuilt from the per-run columns.
void add_assumption_counts(const std::vector<const RunRecord*>& done, json& out) {
  std::vector<std::string> names(verify::kConfigAssumptionNames, verify::kConfigAssumptionNames + verify::kConfigAssumptionCount);
  names.emplace_back(verify::kOmegaAssumptionName);
  json failed = json::object(), unknown = json::object();
  for (const std::string& n : names) {
    std::size_t f = 0, u = 0;
    for (const RunRecord* r : done) {
      f += has_name(r->failed_assumptions, n);
      u += has_name(r->unknown_assumptions, n);
    }
    failed[n] = f;
    unknown[n] = u;
  }
  out["outside_by_assumption"] = failed;
  out["unknown_by_assumption"] = unknown;
}

/// The peak commanded rotor speeds against vehicle.max_rotor_speed (0: not given, nothing exceeds it).
json rotor_speed_json(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done) {
  const double limit = model.config().vehicle.max_rotor_speed;
  std::vector<double> peaks;
  std::size_t above = 0;
  for (const RunRecord* r : done) {
    peaks.push_back(r->peak_rotor_speed);
    above += limit > 0 && r->peak_rotor_speed > limit;
  }
  return {{"max_rotor_speed", limit > 0 ? json(limit) : json(nullptr)},
          {"exceeding_max_rotor_speed", above},
          {"peak_rotor_speed", distribution(peaks)},
          {"note", "peak_rotor_speed: the largest commanded rotor speed of each run [rad/s] (runs.peak_rotor_speed); "
                   "exceeding_max_rotor_speed counts the runs whose peak is above vehicle.max_rotor_speed (the ideal "
                   "actuator applies any speed, the saturated one clips it)"}};
}

/// A worst-run entry's value: the claim's measured value (converged: the raw final error of
/// converged_quantity, as `run --replay` prints it; its ratio to the threshold is reported beside it).
double worst_value(const RunRecord& r, int claim) {
  switch (claim) {
    case verify::kUdBounded: return r.min_ud_norm;
    case verify::kQtilde0Bounded: return r.min_qtilde0;
    case verify::kExponentialDecay: return r.decay_rate;
    case verify::kLyapunovNonincreasing: return r.max_relative_increase;
    default: {
      const FinalError* e = final_error(r.converged_quantity);
      return e ? r.*(e->field) : std::nan("");
    }
  }
}

/// The threshold the worst-run value is judged against (checks.*).
double worst_threshold(const verify::ChecksConfig& c, const RunRecord& r, int claim) {
  switch (claim) {
    case verify::kUdBounded: return c.min_ud_norm;
    case verify::kQtilde0Bounded: return c.min_qtilde0;
    case verify::kExponentialDecay: return c.min_decay_rate;
    case verify::kLyapunovNonincreasing: return c.lyapunov_rise_tolerance;
    default: {
      const FinalError* e = final_error(r.converged_quantity);
      return e ? c.*(e->threshold) : std::nan("");
    }
  }
}

}  // namespace

json build_report(const verify::CheckedModel& model, const json& resolved, const MonteCarloConfig& mc,
                  const std::vector<RunRecord>& records, bool complete, std::uint64_t shard_index,
                  std::uint64_t shard_count, const json& timing) {
  std::vector<const RunRecord*> done;
  for (const auto& r : records)
    if (r.done) done.push_back(&r);
  json rep;
  rep["schema"] = "quadsim.montecarlo/2";
  rep["complete"] = complete;
  rep["n"] = mc.n;
  rep["seed"] = mc.seed;
  rep["shard"] = {{"index", shard_index + 1}, {"count", shard_count}};
  const auto range = shard_range(mc.n, shard_index, shard_count);
  rep["shard"]["begin"] = range.first;
  rep["shard"]["end"] = range.second;
  rep["finished"] = done.size();
  rep["config_hash"] = config_hash(resolved);
  rep["config"] = resolved;
  if (model.monitor_setup()) rep["certificate"] = verify::to_json(model.monitor_setup()->certificate);

  std::size_t inside = 0, outside = 0, unknown = 0, ok = 0, inside_failed = 0, outside_failed = 0;
  std::map<std::string, std::size_t> status_counts;
  for (const RunRecord* r : done) {
    inside += r->inside();
    outside += r->assumptions == Tristate::False;
    unknown += r->assumptions == Tristate::Unknown;
    inside_failed += r->inside() && r->theorem2_fails();
    outside_failed += !r->inside() && r->theorem2_fails();
    ok += r->status == "ok";
    status_counts[r->status]++;
  }
  auto fraction = [](std::size_t k, std::size_t n) { return n ? json(double(k) / double(n)) : json(nullptr); };
  // [lo, hi]: the exact two-sided 95 % Clopper–Pearson interval of the probability behind k of n runs
  // (verify/statistics.hpp); null when n = 0, like the fraction. Added beside the counts, under
  // "interval_95" keys, so that no existing key changes (the report's keys are a contract).
  auto ci95 = [](std::size_t k, std::size_t n) {
    if (!n) return json(nullptr);
    const verify::Interval i = verify::clopper_pearson(k, n, 0.95);
    return json::array({i.lo, i.hi});
  };
  // Per claim: holds / fails / not judged, over all runs and inside the assumptions. Fractions are
  // of the judged runs; a claim with nothing judged inside is "inconclusive", never "holds".
  json claims;
  bool any_fails = false, all_hold = true;
  json inconclusive = json::array();
  for (int c = 0; c < kClaims; ++c) {
    std::size_t h = 0, f = 0, hi = 0, fi = 0;
    for (const RunRecord* r : done) {
      h += r->claim[c] == Outcome::Holds;
      f += r->claim[c] == Outcome::Fails;
      hi += r->inside() && r->claim[c] == Outcome::Holds;
      fi += r->inside() && r->claim[c] == Outcome::Fails;
    }
    const char* status = fi > 0 ? "fails" : hi > 0 ? "holds" : "inconclusive";
    if (verify::kTheorem2Claim[c]) {
      any_fails = any_fails || fi > 0;
      all_hold = all_hold && fi == 0 && hi > 0;
      if (fi == 0 && hi == 0) inconclusive.push_back(verify::kClaimNames[c]);
    }
    claims[verify::kClaimNames[c]] = {{"holds_all", h},
                                      {"fails_all", f},
                                      {"not_judged_all", done.size() - h - f},
                                      {"judged_all", h + f},
                                      {"total", done.size()},
                                      {"fraction_all", fraction(h, h + f)},
                                      {"holds_inside", hi},
                                      {"fails_inside", fi},
                                      {"not_judged_inside", inside - hi - fi},
                                      {"judged_inside", hi + fi},
                                      {"inside", inside},
                                      {"fraction_inside", fraction(hi, hi + fi)},
                                      {"holds_outside", h - hi},
                                      {"fails_outside", f - fi},
                                      {"not_judged_outside", (done.size() - inside) - (h - hi) - (f - fi)},
                                      {"not_inside", done.size() - inside},
                                      {"status_inside", status},
                                      {"part_of_theorem2", verify::kTheorem2Claim[c]}};
    // Each count of the probability it estimates: *_all of all runs (total), *_inside of the runs
    // inside (inside), *_outside of the others (not_inside), fraction_* of the judged runs.
    const std::size_t n_all = done.size(), n_out = done.size() - inside;
    claims[verify::kClaimNames[c]]["interval_95"] = {
        {"holds_all", ci95(h, n_all)},
        {"fails_all", ci95(f, n_all)},
        {"not_judged_all", ci95(n_all - h - f, n_all)},
        {"fraction_all", ci95(h, h + f)},
        {"holds_inside", ci95(hi, inside)},
        {"fails_inside", ci95(fi, inside)},
        {"not_judged_inside", ci95(inside - hi - fi, inside)},
        {"fraction_inside", ci95(hi, hi + fi)},
        {"holds_outside", ci95(h - hi, n_out)},
        {"fails_outside", ci95(f - fi, n_out)},
        {"not_judged_outside", ci95(n_out - (h - hi) - (f - fi), n_out)}};
  }
  rep["claims"] = claims;
  rep["inside_assumptions"] = {{"count", inside},
                               {"fraction", fraction(inside, done.size())},
                               {"outside", outside},
                               {"unknown", unknown}};
  rep["inside_assumptions"]["interval_95"] = {{"count", ci95(inside, done.size())},
                                              {"outside", ci95(outside, done.size())},
                                              {"unknown", ci95(unknown, done.size())}};
  add_assumption_counts(done, rep["inside_assumptions"]);
  json names = json::array();
  for (int c = 0; c < kClaims; ++c)
    if (verify::kTheorem2Claim[c]) names.push_back(verify::kClaimNames[c]);
  const char* status = any_fails ? "fails" : (all_hold && inside > 0) ? "holds" : "inconclusive";
  rep["verdict"] = {
      {"status", status},
      {"theorem2_holds_inside_assumptions", std::string(status) == "holds"},
      {"runs_inside_with_a_failed_claim", inside_failed},
      {"runs_outside_with_a_failed_claim", outside_failed},
      {"numerical_failures", status_counts["solver_failure"]},
      {"inconclusive_claims", inconclusive},
      {"theorem2_claims", names},
      {"note", "Each claim of each run holds, fails or is not judged (solver failure, nothing to decay, a fit "
               "window too short to decide; see runs.not_judged). The verdict uses judged claims of the runs inside "
               "the assumptions: fails if one fails, holds if every Theorem 2 claim holds somewhere inside and "
               "fails nowhere, inconclusive otherwise. Solver failures are counted apart (numerical_failures), never "
               "as failed claims. lyapunov_nonincreasing is reported but not part of the verdict: V's monotonicity "
               "belongs to the continuous-time proof, and the 400 Hz zero-order hold lifts V by O(T^2) near-inverted "
               "DT starts"}};
  // How sure the verdict is: one-sided exact 95 % upper bounds on the probability that a run inside the
  // assumptions fails a Theorem 2 claim, and that a run ends in a solver failure (its runs are not
  // judged: they count in n and never in k, so they are bounded on their own).
  auto bound = [&](std::size_t k, std::size_t n, const std::string& what) {
    const double u = verify::clopper_pearson_upper(k, n, 0.95);
    return json{{"k", k},
                {"n", n},
                {"fraction", fraction(k, n)},
                {"upper_95", u},
                {"interval_95", ci95(k, n)},
                {"method", "Clopper-Pearson exact; upper_95 one-sided 95 %, interval_95 two-sided 95 %"},
                // The bound the words state: upper_95 here; montecarlo --until-bound replaces upper,
                // confidence, rule and text with its sequential bound (valid under its optional stopping).
                {"upper", u},
                {"confidence", 0.95},
                {"rule", "fixed n"},
                {"text", verify::bound_text(what, k, n, u, 0.95)}};
  };
  rep["verdict"]["failure_probability_inside"] = bound(inside_failed, inside, "failure probability inside the assumptions");
  rep["verdict"]["numerical_failure_probability"] =
      bound(status_counts["solver_failure"], done.size(), "solver failure probability");
  rep["verdict"]["interval_95"] = {{"runs_inside_with_a_failed_claim", ci95(inside_failed, inside)},
                                   {"runs_outside_with_a_failed_claim", ci95(outside_failed, done.size() - inside)},
                                   {"numerical_failures", ci95(status_counts["solver_failure"], done.size())}};

  auto collect = [&](double RunRecord::*f) {
    std::vector<double> v;
    for (const RunRecord* r : done) v.push_back(r->*f);
    return v;
  };
  rep["distributions"] = {{"min_ud_norm", distribution(collect(&RunRecord::min_ud_norm))},
                          {"min_qtilde0", distribution(collect(&RunRecord::min_qtilde0))},
                          {"decay_rate", distribution(collect(&RunRecord::decay_rate))},
                          {"convergence_time", distribution(collect(&RunRecord::convergence_time))},
                          {"position_error", distribution(collect(&RunRecord::position_error))},
                          {"velocity_error", distribution(collect(&RunRecord::velocity_error))},
                          {"attitude_error_deg", distribution(collect(&RunRecord::attitude_error_deg))},
                          {"body_rate_error", distribution(collect(&RunRecord::body_rate_error))},
                          {"max_relative_increase", distribution(collect(&RunRecord::max_relative_increase))}};

  // Worst runs per claim: failed runs first (inside the assumptions before outside), then by value.
  struct Key {
    double RunRecord::*field;
    bool larger_is_worse;
  };
  const Key keys[kClaims] = {{&RunRecord::min_ud_norm, false},
                             {&RunRecord::min_qtilde0, false},
                             {&RunRecord::decay_rate, false},
                             {&RunRecord::max_relative_increase, true},
                             {&RunRecord::converged_ratio, true}};
  json worst;
  for (int c = 0; c < kClaims; ++c) {
    std::vector<const RunRecord*> v = done;
    const Key k = keys[c];
    auto badness = [&](const RunRecord* r) {
      const double x = r->*k.field;
      if (!std::isfinite(x)) return std::numeric_limits<double>::infinity();
      return k.larger_is_worse ? x : -x;
    };
    std::stable_sort(v.begin(), v.end(), [&](const RunRecord* a, const RunRecord* b) {
      // fails inside, fails outside, not judged, holds
      auto rank = [&](const RunRecord* r) {
        return r->claim[c] == Outcome::Fails ? (r->inside() ? 0 : 1) : r->claim[c] == Outcome::NotJudged ? 2 : 3;
      };
      const int ra = rank(a), rb = rank(b);
      if (ra != rb) return ra < rb;
      const double ba = badness(a), bb = badness(b);
      if (ba != bb) return ba > bb;
      return a->index < b->index;
    });
    json list = json::array();
    for (int i = 0; i < mc.worst_runs && i < static_cast<int>(v.size()); ++i) {
      const RunRecord* r = v[i];
      json item = {{"index", r->index},
                      {"holds", outcome_json(r->claim[c])},
                      {"verdict", verify::to_string(r->claim[c])},
                      {"inside_assumptions", r->inside()},
                      {"assumptions", assumptions_name(r->assumptions)},
                      {"status", r->status},
                      {"value", util::finite_or_null(worst_value(*r, c))},
                      {"threshold", util::finite_or_null(worst_threshold(model.checks(), *r, c))},
                      {"initial_state", initial_state_json(mc, r->index)},
                      {"replay", "quadsim run --replay REPORT --index " + std::to_string(r->index) + " --output DIR"}};
      if (c == verify::kConverged) {
        item["quantity"] = r->converged_quantity;
        item["ratio"] = util::finite_or_null(r->converged_ratio);  // value / threshold, what the ranking uses
      }
      list.push_back(item);
    }
    worst[verify::kClaimNames[c]] = list;
  }
  rep["worst_runs"] = worst;

  json failures = json::array();
  for (const RunRecord* r : done)
    if (r->status != "ok" && failures.size() < 100) failures.push_back({{"index", r->index}, {"status", r->status}, {"message", r->message}});
  rep["failures"] = {{"ok", ok},
                     {"diverged", status_counts["diverged"]},
                     {"solver_failure", status_counts["solver_failure"]},
                     {"controller_failure", status_counts["controller_failure"]},
                     {"list", failures}};
  rep["failures"]["interval_95"] = {{"ok", ci95(ok, done.size())},
                                    {"diverged", ci95(status_counts["diverged"], done.size())},
                                    {"solver_failure", ci95(status_counts["solver_failure"], done.size())},
                                    {"controller_failure", ci95(status_counts["controller_failure"], done.size())}};

  rep["rotor_speed"] = rotor_speed_json(model, done);

  // Compact per-run table (one array per column): enough to rebuild every aggregate (merge) and to plot.
  json t;
  std::vector<std::string> cols = {"index", "status", "message", "inside_assumptions", "assumptions", "all_claims_hold",
                                   "theorem2_claims_hold", "failed_claims", "not_judged", "converged_quantity"};
  for (const auto& c : cols) t[c] = json::array();
  for (int c = 0; c < kClaims; ++c) t[std::string("claim_") + verify::kClaimNames[c]] = json::array();
  for (const auto& [name, f] : kNumericColumns) t[name] = json::array();
  t["steps"] = json::array();
  t["rhs_evals"] = json::array();
  t["failed_assumptions"] = json::array();
  t["unknown_assumptions"] = json::array();
  t["peak_rotor_speed"] = json::array();
  for (const RunRecord* r : done) {
    t["failed_assumptions"].push_back(r->failed_assumptions);
    t["unknown_assumptions"].push_back(r->unknown_assumptions);
    t["peak_rotor_speed"].push_back(util::finite_or_null(r->peak_rotor_speed));
    t["index"].push_back(r->index);
    t["status"].push_back(r->status);
    t["message"].push_back(r->message);
    t["inside_assumptions"].push_back(r->inside());
    t["assumptions"].push_back(assumptions_name(r->assumptions));
    t["not_judged"].push_back(r->not_judged);
    t["converged_quantity"].push_back(r->converged_quantity);
    t["all_claims_hold"].push_back(r->all_claims());
    t["theorem2_claims_hold"].push_back(r->theorem2_claims());
    std::string failed;
    for (int c = 0; c < kClaims; ++c) {
      t[std::string("claim_") + verify::kClaimNames[c]].push_back(outcome_json(r->claim[c]));
      if (r->claim[c] == Outcome::Fails) failed += (failed.empty() ? "" : ",") + std::string(verify::kClaimNames[c]);
    }
    t["failed_claims"].push_back(failed);
    for (const auto& [name, f] : kNumericColumns) t[name].push_back(util::finite_or_null(r->*f));
    t["steps"].push_back(r->steps);
    t["rhs_evals"].push_back(r->rhs_evals);
  }
  rep["runs"] = t;
  rep["timing"] = timing;
  return rep;
}

std::vector<RunRecord> records_from_report(const json& rep) {
  const json& t = rep.at("runs");
  const std::size_t n = t.at("index").size();
  std::vector<RunRecord> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    RunRecord& r = out[i];
    r.done = true;
    r.index = t["index"][i].get<std::uint64_t>();
    r.status = t["status"][i].get<std::string>();
    r.message = t["message"][i].get<std::string>();
    r.assumptions = assumptions_from(t.at("assumptions")[i].get<std::string>());
    r.not_judged = t.at("not_judged")[i].get<std::string>();
    r.converged_quantity = t.at("converged_quantity")[i].get<std::string>();
    for (int c = 0; c < kClaims; ++c) r.claim[c] = outcome_from(t[std::string("claim_") + verify::kClaimNames[c]][i]);
    for (const auto& [name, f] : kNumericColumns) r.*f = get_num(t[name][i]);
    r.steps = t["steps"][i].get<long>();
    r.rhs_evals = t["rhs_evals"][i].get<long>();
    // Columns added later: a report written before them has none (its runs count under no assumption
    // and no rotor speed).
    if (t.contains("failed_assumptions")) r.failed_assumptions = t["failed_assumptions"][i].get<std::string>();
    if (t.contains("unknown_assumptions")) r.unknown_assumptions = t["unknown_assumptions"][i].get<std::string>();
    r.peak_rotor_speed = t.contains("peak_rotor_speed") ? get_num(t["peak_rotor_speed"][i]) : std::nan("");
  }
  return out;
}

}  // namespace quadsim::montecarlo
