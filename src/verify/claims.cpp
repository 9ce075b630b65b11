#include "quadsim/verify/claims.hpp"

#include <cstring>
#include <stdexcept>
#include <string>

#include "quadsim/util/json.hpp"

namespace quadsim::verify {

using nlohmann::json;

const char* to_string(Outcome o) {
  switch (o) {
    case Outcome::Holds: return "holds";
    case Outcome::Fails: return "fails";
    case Outcome::NotJudged: return "not_judged";
  }
  return "not_judged";
}

json to_json(const Verdict& v) {
  json j = {{"holds", v.judged() ? json(v.holds()) : json(nullptr)},
            {"verdict", to_string(v.outcome)},
            {"value", util::finite_or_null(v.value)},
            {"threshold", util::finite_or_null(v.threshold)}};
  if (*v.reason) j["reason"] = v.reason;
  return j;
}

void ClaimsResult::add(const ClaimVerdict& c) {
  if (claim_count >= kMaxClaims) throw std::length_error(std::string("claim set ") + set + ": more than 8 claims");
  claims[claim_count++] = c;
}

void ClaimsResult::add_metric(const char* name, const char* unit, double value) {
  if (metric_count >= kMaxMetrics) throw std::length_error(std::string("claim set ") + set + ": more than 16 metrics");
  metrics[metric_count++] = ClaimMetric{name, unit, value};
}

const ClaimVerdict* ClaimsResult::find(std::string_view name) const {
  for (int i = 0; i < claim_count; ++i)
    if (name == claims[i].name) return &claims[i];
  return nullptr;
}

const ClaimMetric* ClaimsResult::find_metric(std::string_view name) const {
  for (int i = 0; i < metric_count; ++i)
    if (name == metrics[i].name) return &metrics[i];
  return nullptr;
}

json to_json(const ClaimVerdict& c) {
  json j = to_json(c.verdict);
  j["source"] = c.source;
  if (*c.quantity) j["quantity"] = c.quantity;
  j["assumptions"] = assumptions_name(c.assumptions);
  if (*c.assumptions_reason) j["assumptions_reason"] = c.assumptions_reason;
  return j;
}

json to_json(const ClaimsResult& r) {
  json claims = json::object(), metrics = json::object(), units = json::object();
  for (int i = 0; i < r.claim_count; ++i) claims[r.claims[i].name] = to_json(r.claims[i]);
  for (int i = 0; i < r.metric_count; ++i) {
    metrics[r.metrics[i].name] = util::finite_or_null(r.metrics[i].value);
    units[r.metrics[i].name] = r.metrics[i].unit;
  }
  return {{"set", r.set}, {"claims", claims}, {"metrics", metrics}, {"units", units}};
}

}  // namespace quadsim::verify
