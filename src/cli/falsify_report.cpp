// See falsify_report.hpp.
#include "falsify_report.hpp"

#include <cmath>
#include <cstdio>

#include "quadsim/io/json_util.hpp"
#include "quadsim/math/quaternion.hpp"

namespace quadsim::cli {

using nlohmann::json;

json margin_json(double m) { return std::isfinite(m) ? json(m) : m > 0 ? json(nullptr) : json("-inf"); }

json state_json(const sim::InitialStateConfig& s) {
  return {{"position", util::json_array(s.position_W)},
          {"velocity", util::json_array(s.velocity_W)},
          {"body_rate", util::json_array(s.body_rate_B)},
          {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}};
}

/// One flight of the report: its coordinates, state, margin, verdict, assumptions.
json flight_json(const montecarlo::SearchSpace& space, const std::vector<double>& u, const montecarlo::FalsifyFlight& f,
                 std::uint64_t evaluation) {
  const sim::InitialStateConfig x0 = montecarlo::to_initial_state(space.at(u.data()));
  return {{"evaluation", evaluation},
          {"u", u},  // in search_space.coordinates order
          {"initial_state", state_json(x0)},
          {"tilt0_deg", math::tilt_angle(x0.attitude_WB) * 180.0 / math::kPi},
          {"body_rate0", x0.body_rate_B.norm()},
          {"speed0", x0.velocity_W.norm()},
          {"margin", margin_json(f.margin)},
          {"value", util::finite_or_null(f.verdict.value)},
          {"threshold", util::finite_or_null(f.verdict.threshold)},
          {"verdict", verify::to_string(f.verdict.outcome)},
          {"reason", f.verdict.reason},
          {"status", f.status},
          {"message", f.message},
          {"assumptions", verify::assumptions_name(f.assumptions)},
          {"omega_tilde0", util::finite_or_null(f.omega_tilde0)},
          {"omega_tilde0_bound", util::finite_or_null(f.omega_tilde0_bound)}};
}

/// A rate in a message: 400, 3200, 12.5.
std::string hz_text(double rate) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", rate);
  return b;
}

/// The report's `rate_refinement`: the best flight's start flown again at rate_hz x 2^k.
json refinement_json(const montecarlo::RateRefinement& rr) {
  json rates = json::array(), per_rate = json::array();
  for (const montecarlo::RateFlight& r : rr.flights) {
    const montecarlo::FalsifyFlight& f = r.flight;
    rates.push_back(r.rate_hz);
    per_rate.push_back({{"rate_hz", r.rate_hz},
                        {"status", f.status},
                        {"verdict", verify::to_string(f.verdict.outcome)},
                        {"value", util::finite_or_null(f.verdict.value)},
                        {"threshold", util::finite_or_null(f.verdict.threshold)},
                        {"margin", margin_json(f.margin)},
                        {"assumptions", verify::assumptions_name(f.assumptions)}});
  }
  return {{"levels", rr.levels},
          {"rates_hz", rates},
          {"per_rate", per_rate},
          {"kind", montecarlo::to_string(rr.result.kind)},
          {"reason", rr.result.reason},
          {"complete", rr.complete},
          {"definition",
           "the best flight's initial state flown again at controller.rate_hz x 2^k, k = 0..levels, everything else "
           "unchanged (checks, so every threshold, the same; simulation.max_total_steps x 2^k, a per-flight budget of an "
           "integrator restarted every period). As the period shrinks the sampled loop tends to the continuous-time "
           "closed loop of Theorem 2: sampled_data = fails at the base rate and holds from some rate on up to the "
           "highest (the hold's effect); persists = fails at every rate with the highest rate's margin at most half "
           "the base rate's (a candidate counterexample of the continuous-time claim); inconclusive = anything else"}};
}

/// The summary line of a refinement, e.g. "fails at 400 Hz, holds at 800, 1600, 3200 Hz: a sampled-data
/// effect of the hold".
std::string refinement_line(const montecarlo::RateRefinement& rr, bool inside_only, verify::Tristate best_assumptions) {
  std::string s = "rate refinement: " + montecarlo::verdict_pattern(rr.flights) + ": ";
  switch (rr.result.kind) {
    case montecarlo::RefinementKind::SampledData: return s + "a sampled-data effect of the hold";
    case montecarlo::RefinementKind::Persists: {
      s += "persists at " + hz_text(rr.flights.back().rate_hz) + " Hz: ";
      if (inside_only) return s + "a candidate counterexample to the continuous-time claim";
      return s + "not an effect of the hold; " +
             (best_assumptions == verify::Tristate::True
                  ? "the start is inside Theorem 2's assumptions (--inside-only searches for counterexamples)"
                  : "the start is outside Theorem 2's assumptions, so no counterexample to the theorem");
    }
    case montecarlo::RefinementKind::Inconclusive: break;
  }
  return s + "inconclusive: " + rr.result.reason;
}

}  // namespace quadsim::cli
