// The Monte-Carlo report's per-claim parts that follow the model's claim set (report.cpp builds the rest):
// worst runs, the per-run table and its reader (merge), and the generic claims' section.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "quadsim/math/rng.hpp"
#include "quadsim/model/model_error.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/sim/world.hpp"
#include "quadsim/util/json.hpp"
#include "quadsim/verify/statistics.hpp"
#include "report_columns.hpp"

namespace quadsim::montecarlo::report_detail {

json initial_state_json(const MonteCarloConfig& mc, std::uint64_t index) {
  const sim::InitialStateConfig s = initial_state_of(mc, index);
  return {{"position", util::json_array(s.position_W)},
          {"velocity", util::json_array(s.velocity_W)},
          {"body_rate", util::json_array(s.body_rate_B)},
          {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}};
}

namespace {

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

/// A worst-run entry's value: the claim's measured value (converged: the raw final error of
/// converged_quantity, as `run --replay` prints it; its ratio to the threshold is reported beside it).
double kang_worst_value(const RunRecord& r, int claim) {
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

/// The value claim c's worst runs are ranked by: Kang's own record fields (as the report always ranked
/// them; converged by its ratio), another set's verdict value.
double worst_value(bool kang, int c, const RunRecord& r) {
  if (!kang) return r.claim_value[c];
  static constexpr double RunRecord::*kKang[verify::kClaimCount] = {
      &RunRecord::min_ud_norm, &RunRecord::min_qtilde0, &RunRecord::decay_rate, &RunRecord::max_relative_increase,
      &RunRecord::converged_ratio};
  return r.*kKang[c];
}

/// The runs of claim c, worst first: fails inside, fails outside, not judged, holds; then by value.
std::vector<const RunRecord*> worst_first(const verify::CheckedModel& model, int c, std::vector<const RunRecord*> v) {
  const bool kang = model.monitor_setup() != nullptr, larger_is_worse = model.own_claim_larger_is_worse(c);
  auto badness = [&](const RunRecord* r) {
    const double x = worst_value(kang, c, *r);
    if (!std::isfinite(x)) return std::numeric_limits<double>::infinity();
    return larger_is_worse ? x : -x;
  };
  auto rank = [&](const RunRecord* r) {
    const bool in = r->claim_assumptions[c] == verify::Tristate::True;
    return r->claim[c] == Outcome::Fails ? (in ? 0 : 1) : r->claim[c] == Outcome::NotJudged ? 2 : 3;
  };
  std::stable_sort(v.begin(), v.end(), [&](const RunRecord* a, const RunRecord* b) {
    const int ra = rank(a), rb = rank(b);
    if (ra != rb) return ra < rb;
    const double ba = badness(a), bb = badness(b);
    if (ba != bb) return ba > bb;
    return a->index < b->index;
  });
  return v;
}

}  // namespace

json worst_runs_json(const verify::CheckedModel& model, const MonteCarloConfig& mc, const std::vector<const RunRecord*>& done) {
  const bool kang = model.monitor_setup() != nullptr;
  json worst = json::object();
  for (int c = 0; c < model.own_claim_count(); ++c) {
    const std::vector<const RunRecord*> v = worst_first(model, c, done);
    json list = json::array();
    for (int i = 0; i < mc.worst_runs && i < static_cast<int>(v.size()); ++i) {
      const RunRecord* r = v[i];
      const verify::Tristate a = r->claim_assumptions[c];
      json item = {{"index", r->index},
                   {"holds", outcome_json(r->claim[c])},
                   {"verdict", verify::to_string(r->claim[c])},
                   {"inside_assumptions", a == verify::Tristate::True},
                   {"assumptions", assumptions_name(a)},
                   {"status", r->status},
                   {"value", util::finite_or_null(kang ? kang_worst_value(*r, c) : r->claim_value[c])},
                   {"initial_state", initial_state_json(mc, r->index)},
                   {"replay", "quadsim run --replay REPORT --index " + std::to_string(r->index) + " --output DIR"}};
      if (kang) item["threshold"] = util::finite_or_null(worst_threshold(model.checks(), *r, c));
      if (kang && c == verify::kConverged) {
        item["quantity"] = r->converged_quantity;
        item["ratio"] = util::finite_or_null(r->converged_ratio);  // value / threshold, what the ranking uses
      }
      list.push_back(item);
    }
    worst[model.own_claim_name(c)] = list;
  }
  return worst;
}

namespace {

/// The sampled model-error factors of each run as columns model_error_<factor> (only the factors drawn per
/// run: a fixed factor is in the config). Run i's factors are a pure function of (environment.seed, i)
/// (sim/world.hpp's kModelErrorStream), the draw the flight made, so they are computed here from the index.
void add_model_error_columns(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done, json& t) {
  const sim::WorldSettings& w = model.config().world;
  const model::ModelErrorParams& p = w.model_error;
  if (!p.sampled()) return;
  using F = model::ModelErrorFactors;
  const std::pair<const char*, std::pair<const model::FactorRange*, double F::*>> factors[] = {
      {"model_error_mass", {&p.mass, &F::mass}},
      {"model_error_inertia", {&p.inertia, &F::inertia}},
      {"model_error_thrust_coefficient", {&p.thrust_coefficient, &F::thrust_coefficient}},
      {"model_error_torque_coefficient", {&p.torque_coefficient, &F::torque_coefficient}},
      {"model_error_arm_length", {&p.arm_length, &F::arm_length}}};
  for (const auto& [name, what] : factors)
    if (!what.first->fixed()) t[name] = json::array();
  for (const RunRecord* r : done) {
    const F f = model::sample_model_error(p, math::RunRng(w.seed, r->index, sim::kModelErrorStream));
    for (const auto& [name, what] : factors)
      if (!what.first->fixed()) t[name].push_back(f.*(what.second));
  }
}

}  // namespace

json runs_table_json(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done) {
  const bool kang = model.monitor_setup() != nullptr;
  const int n_claims = model.own_claim_count();
  json t;
  std::vector<std::string> cols = {"index", "status", "message", "inside_assumptions", "assumptions", "all_claims_hold",
                                   "theorem2_claims_hold", "failed_claims", "not_judged", "converged_quantity",
                                   "generic_claims_hold", "failed_assumptions", "unknown_assumptions"};
  for (const char* g : verify::kGenericClaimNames) cols.push_back(std::string("generic_") + g);
  for (int c = 0; c < n_claims; ++c) {
    cols.push_back(std::string("claim_") + model.own_claim_name(c));
    if (!kang) cols.push_back(std::string("assumptions_") + model.own_claim_name(c));
    if (!kang) cols.push_back(std::string("claim_value_") + model.own_claim_name(c));
  }
  for (const auto& c : cols) t[c] = json::array();
  for (const auto& [name, f] : kNumericColumns) t[name] = json::array();
  for (const auto& [name, f] : kGenericNumericColumns) t[name] = json::array();
  t["steps"] = json::array();
  t["rhs_evals"] = json::array();
  for (const RunRecord* r : done) {
    t["index"].push_back(r->index);
    t["status"].push_back(r->status);
    t["message"].push_back(r->message);
    t["inside_assumptions"].push_back(r->inside());
    t["assumptions"].push_back(assumptions_name(r->assumptions));
    t["not_judged"].push_back(r->not_judged);
    t["converged_quantity"].push_back(r->converged_quantity);
    t["all_claims_hold"].push_back(r->all_claims());
    t["theorem2_claims_hold"].push_back(r->theorem2_claims());
    t["generic_claims_hold"].push_back(r->generic_claims());
    t["failed_assumptions"].push_back(r->failed_assumptions);
    t["unknown_assumptions"].push_back(r->unknown_assumptions);
    for (int g = 0; g < verify::kGenericClaimCount; ++g)
      t[std::string("generic_") + verify::kGenericClaimNames[g]].push_back(outcome_json(r->generic[g]));
    std::string failed;
    for (int c = 0; c < n_claims; ++c) {
      const std::string name = model.own_claim_name(c);
      t["claim_" + name].push_back(outcome_json(r->claim[c]));
      if (!kang) t["assumptions_" + name].push_back(assumptions_name(r->claim_assumptions[c]));
      if (!kang) t["claim_value_" + name].push_back(util::finite_or_null(r->claim_value[c]));
      if (r->claim[c] == Outcome::Fails) failed += (failed.empty() ? "" : ",") + name;
    }
    t["failed_claims"].push_back(failed);
    for (const auto& [name, f] : kNumericColumns) t[name].push_back(util::finite_or_null(r->*f));
    for (const auto& [name, f] : kGenericNumericColumns) t[name].push_back(util::finite_or_null(r->*f));
    t["steps"].push_back(r->steps);
    t["rhs_evals"].push_back(r->rhs_evals);
  }
  add_model_error_columns(model, done, t);
  return t;
}

namespace {

/// Holds / fails / not judged of generic claim g over the runs, with exact 95 % intervals.
json generic_claim_tally(const std::vector<const RunRecord*>& done, int g) {
  std::size_t h = 0, f = 0;
  for (const RunRecord* r : done) {
    h += r->generic[g] == Outcome::Holds;
    f += r->generic[g] == Outcome::Fails;
  }
  const std::size_t n = done.size();
  auto ci95 = [](std::size_t k, std::size_t m) {
    if (!m) return json(nullptr);
    const verify::Interval i = verify::clopper_pearson(k, m, 0.95);
    return json::array({i.lo, i.hi});
  };
  return {{"holds", h},
          {"fails", f},
          {"not_judged", n - h - f},
          {"total", n},
          {"fraction", h + f ? json(double(h) / double(h + f)) : json(nullptr)},
          {"interval_95", {{"holds", ci95(h, n)}, {"fails", ci95(f, n)}, {"fraction", ci95(h, h + f)}}}};
}

}  // namespace

void add_generic_claims(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done, json& rep) {
  json names = json::array(), statement = json::array();
  for (int c = 0; c < model.own_claim_count(); ++c) {
    names.push_back(model.own_claim_name(c));
    statement.push_back(model.own_claim_in_statement(c));
  }
  rep["claim_set"] = {{"name", model.claim_set_name()}, {"claims", names}, {"part_of_statement", statement}};
  json g = json::object();
  std::size_t all = 0;
  for (const RunRecord* r : done) all += r->generic_claims();
  for (int k = 0; k < verify::kGenericClaimCount; ++k) g[verify::kGenericClaimNames[k]] = generic_claim_tally(done, k);
  json dist = json::object();
  for (const auto& [name, f] : kGenericNumericColumns) {
    std::vector<double> v;
    for (const RunRecord* r : done) v.push_back(r->*f);
    dist[name] = distribution(std::move(v));
  }
  const verify::TrackingThresholds& k = model.generic_setup().tracking;
  rep["generic_claims"] = {{"claims", g},
                           {"runs_with_all_generic_claims_holding", all},
                           {"distributions", dist},
                           {"thresholds", {{"tracking", {{"settling_time", k.settling_time},
                                                         {"position", k.position},
                                                         {"velocity", k.velocity}}}}}};
}

}  // namespace quadsim::montecarlo::report_detail

namespace quadsim::montecarlo {

using namespace report_detail;

std::vector<RunRecord> records_from_report(const json& rep) {
  const json& t = rep.at("runs");
  const std::size_t n = t.at("index").size();
  // The claim set's names: the report's claim_set (reports written before it are Kang's).
  std::vector<std::string> names(verify::kClaimNames, verify::kClaimNames + verify::kClaimCount);
  unsigned mask = 0;
  for (int c = 0; c < verify::kClaimCount; ++c) mask |= verify::kTheorem2Claim[c] ? 1u << c : 0u;
  if (rep.contains("claim_set")) {
    names = rep["claim_set"].at("claims").get<std::vector<std::string>>();
    const std::vector<bool> in = rep["claim_set"].at("part_of_statement").get<std::vector<bool>>();
    mask = 0;
    for (std::size_t c = 0; c < in.size(); ++c) mask |= in[c] ? 1u << c : 0u;
  }
  if (names.size() > RunRecord::kMaxClaims) throw std::runtime_error("report: claim_set lists more than 8 claims");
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
    r.claim_count = static_cast<int>(names.size());
    r.theorem_mask = mask;
    for (int c = 0; c < r.claim_count; ++c) {
      r.claim[c] = outcome_from(t.at("claim_" + names[c])[i]);
      const auto a = t.find("assumptions_" + names[c]);
      r.claim_assumptions[c] = a != t.end() ? assumptions_from((*a)[i].get<std::string>()) : r.assumptions;
      const auto v = t.find("claim_value_" + names[c]);
      if (v != t.end()) r.claim_value[c] = get_num((*v)[i]);
    }
    for (int g = 0; g < verify::kGenericClaimCount; ++g) {
      const auto col = t.find(std::string("generic_") + verify::kGenericClaimNames[g]);
      if (col != t.end()) r.generic[g] = outcome_from((*col)[i]);
    }
    for (const auto& [name, f] : kNumericColumns) r.*f = get_num(t[name][i]);
    for (const auto& [name, f] : kGenericNumericColumns)
      if (t.contains(name)) r.*f = get_num(t[name][i]);
    r.steps = t["steps"][i].get<long>();
    r.rhs_evals = t["rhs_evals"][i].get<long>();
    // Columns added later: a report written before them has none (its runs count under no assumption).
    if (t.contains("failed_assumptions")) r.failed_assumptions = t["failed_assumptions"][i].get<std::string>();
    if (t.contains("unknown_assumptions")) r.unknown_assumptions = t["unknown_assumptions"][i].get<std::string>();
  }
  return out;
}

}  // namespace quadsim::montecarlo
