// The assumptions a flight is judged under, by name: which of Theorem 2's assumptions failed (or are
// unknown) for a Kang flight, which conditions of Lee's propositions failed per claim, and — from the
// configuration alone, before flying — whether no run can be inside Theorem 2's assumptions at all.
// The names are the reports' (summary.json's claims.theorem2_assumptions.failed / unknown).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/verify/lee_monitor.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::verify {

/// Theorem 2's assumptions that depend on the configuration only, in report order.
inline constexpr int kConfigAssumptionCount = 5;
/// Their names, in report order (KangClaimsSetup / KangClaimsResult flags dt_shaping, gain_condition,
/// theory_law, ideal_actuator, smooth_reference).
inline constexpr const char* kConfigAssumptionNames[kConfigAssumptionCount] = {
    "dt_shaping", "gain_condition", "theory_attitude_mode", "ideal_actuator", "smooth_reference"};
/// The assumption that depends on the start: ‖ω̃(0)‖ within its certified bound.
inline constexpr const char* kOmegaAssumptionName = "omega_tilde0_within_bound";

/// Assumptions by name: those known false and those that could not be evaluated.
struct AssumptionNames {
  std::vector<std::string> failed;   ///< known false, in report order
  std::vector<std::string> unknown;  ///< not evaluable (no sample, no computable bound), in report order
  bool empty() const { return failed.empty() && unknown.empty(); }
};

/// The failed and unknown Theorem 2 assumptions of a Kang flight, in report order (the configuration's
/// five, then omega_tilde0_within_bound). Both empty exactly when the flight is inside.
AssumptionNames theorem2_assumption_names(const KangClaimsResult& r);

/// One phrase for tables: "failed: ideal_actuator, dt_shaping; unknown: omega_tilde0_within_bound (why)",
/// the why being KangClaimsResult::omega_unknown_reason; "" when the flight is inside.
std::string assumptions_reason(const KangClaimsResult& r);

/// `summary` (a Kang flight's summary.json) with claims.theorem2_assumptions.reason set to
/// assumptions_reason(r) when the flight is not inside, for the run table: summary.json itself keeps the
/// monitor's reason (the failed and unknown names are its theorem2_assumptions.failed / unknown).
nlohmann::json with_assumptions_reason(nlohmann::json summary, const KangClaimsResult& r);

/// The failed and unknown conditions of claim `claim` (LeeClaimIndex) of a Lee flight: "ideal_actuator"
/// (all claims), then "prop1" (attitude_error_bounded, converged), "prop2" (position_error_bounded,
/// exponential_decay) or "prop2_gains" (converged), the proposition's own condition sets
/// (verify/lee_conditions.hpp). Before any sample everything is unknown ("no_controller_sample").
/// Precondition: 0 ≤ claim < kLeeClaimCount.
AssumptionNames lee_assumption_names(const LeeClaimsResult& r, int claim);

/// Theorem 2's configuration assumptions that are false for `setup`, in report order: if any, no run of
/// this configuration can be inside the assumptions, whatever its start (the start-dependent one,
/// omega_tilde0_within_bound, needs a flight). Empty when some start can be inside.
std::vector<std::string> config_failed_assumptions(const KangClaimsSetup& setup);

/// The same for Lee's propositions: {"ideal_actuator"} when the wrench is not applied as commanded (no
/// run is inside any proposition), empty otherwise (the rest depends on the start).
std::vector<std::string> config_failed_assumptions(const LeeClaimsSetup& setup);

/// Comma-separated names ("a,b"; "" for none), the spelling of the Monte-Carlo run table.
std::string join_names(const std::vector<std::string>& names, const char* separator = ",");

}  // namespace quadsim::verify
