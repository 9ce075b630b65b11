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
  // Written only when set, so that a study without them keeps its resolved config and config hash.
  if (s.attitude == AttitudeDistribution::TiltLimited && s.min_tilt_deg > 0) att["min_tilt_deg"] = s.min_tilt_deg;
  if (s.attitude == AttitudeDistribution::Fixed)
    att["quaternion"] = {s.fixed_attitude.w(), s.fixed_attitude.x(), s.fixed_attitude.y(), s.fixed_attitude.z()};
  json j = {{"n", mc.n},
            {"seed", mc.seed},
            {"attitude", att},
            {"position_min", util::json_array(s.position_min)},
            {"position_max", util::json_array(s.position_max)},
            {"velocity_radius", s.velocity_radius},
            {"body_rate_radius", s.body_rate_radius},
            {"worst_runs", mc.worst_runs}};
  if (s.velocity_min_radius > 0) j["velocity_min_radius"] = s.velocity_min_radius;
  if (s.body_rate_min_radius > 0) j["body_rate_min_radius"] = s.body_rate_min_radius;
  return j;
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
    inside_failed += r->fails_inside();
    outside_failed += r->fails_outside();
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
  const bool kang = model.monitor_setup() != nullptr;
  const int n_claims = model.own_claim_count();
  for (int c = 0; c < n_claims; ++c) {
    const char* name = model.own_claim_name(c);
    // Inside this claim's assumptions (Kang: the run's, the same for every claim; Lee: its proposition's).
    std::size_t h = 0, f = 0, hi = 0, fi = 0, inside_c = 0;
    for (const RunRecord* r : done) {
      const bool in = r->claim_assumptions[c] == Tristate::True;
      inside_c += in;
      h += r->claim[c] == Outcome::Holds;
      f += r->claim[c] == Outcome::Fails;
      hi += in && r->claim[c] == Outcome::Holds;
      fi += in && r->claim[c] == Outcome::Fails;
    }
    const char* status = fi > 0 ? "fails" : hi > 0 ? "holds" : "inconclusive";
    const bool in_statement = model.own_claim_in_statement(c);
    if (in_statement) {
      any_fails = any_fails || fi > 0;
      all_hold = all_hold && fi == 0 && hi > 0;
      if (fi == 0 && hi == 0) inconclusive.push_back(name);
    }
    json& entry = claims[name];
    entry = {{"holds_all", h},
                                      {"fails_all", f},
                                      {"not_judged_all", done.size() - h - f},
                                      {"judged_all", h + f},
                                      {"total", done.size()},
                                      {"fraction_all", fraction(h, h + f)},
                                      {"holds_inside", hi},
                                      {"fails_inside", fi},
                                      {"not_judged_inside", inside_c - hi - fi},
                                      {"judged_inside", hi + fi},
                                      {"inside", inside_c},
                                      {"fraction_inside", fraction(hi, hi + fi)},
                                      {"holds_outside", h - hi},
                                      {"fails_outside", f - fi},
                                      {"not_judged_outside", (done.size() - inside_c) - (h - hi) - (f - fi)},
                                      {"not_inside", done.size() - inside_c},
                                      {"status_inside", status},
                                      {"part_of_theorem2", kang && in_statement}};
    if (!kang) entry["part_of_statement"] = in_statement;
    // Each count of the probability it estimates: *_all of all runs (total), *_inside of the runs
    // inside (inside), *_outside of the others (not_inside), fraction_* of the judged runs.
    const std::size_t n_all = done.size(), n_out = done.size() - inside_c;
    entry["interval_95"] = {
        {"holds_all", ci95(h, n_all)},
        {"fails_all", ci95(f, n_all)},
        {"not_judged_all", ci95(n_all - h - f, n_all)},
        {"fraction_all", ci95(h, h + f)},
        {"holds_inside", ci95(hi, inside_c)},
        {"fails_inside", ci95(fi, inside_c)},
        {"not_judged_inside", ci95(inside_c - hi - fi, inside_c)},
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
  for (int c = 0; c < n_claims; ++c)
    if (model.own_claim_in_statement(c)) names.push_back(model.own_claim_name(c));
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

  rep["worst_runs"] = worst_runs_json(model, mc, done);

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
  // A study with a ground counts its crashes separately (written only then: without a ground none can occur).
  if (model.config().world.ground.enabled) {
    rep["failures"]["crashed"] = status_counts["crashed"];
    rep["failures"]["interval_95"]["crashed"] = ci95(status_counts["crashed"], done.size());
  }

  rep["rotor_speed"] = rotor_speed_json(model, done);
  rep["runs"] = runs_table_json(model, done);
  add_generic_claims(model, done, rep);
  rep["timing"] = timing;
  return rep;
}

}  // namespace quadsim::montecarlo
