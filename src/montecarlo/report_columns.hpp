// What report.cpp writes and merge.cpp reads back (private to src/montecarlo): one definition of the
// per-run table's columns and value spellings, so writer and reader cannot drift apart.
#pragma once

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "quadsim/montecarlo/batch.hpp"

namespace quadsim::montecarlo::report_detail {
using nlohmann::json;
inline double get_num(const json& v) { return v.is_number() ? v.get<double>() : std::nan(""); }
using verify::Outcome;
using verify::Tristate;

inline json outcome_json(Outcome o) { return o == Outcome::NotJudged ? json(nullptr) : json(o == Outcome::Holds); }
inline Outcome outcome_from(const json& v) {
  if (v.is_boolean()) return v.get<bool>() ? Outcome::Holds : Outcome::Fails;
  return Outcome::NotJudged;
}
using verify::assumptions_name;
inline Tristate assumptions_from(const std::string& s) {
  return s == "inside" ? Tristate::True : s == "outside" ? Tristate::False : Tristate::Unknown;
}

// The numeric columns of the per-run table: written by build_report and read back by merge, from this
// one list so the two cannot drift apart.
inline const std::pair<const char*, double RunRecord::*> kNumericColumns[] = {
    {"tilt0_deg", &RunRecord::tilt0_deg},
    {"body_rate0", &RunRecord::body_rate0},
    {"speed0", &RunRecord::speed0},
    {"min_ud_norm", &RunRecord::min_ud_norm},
    {"min_qtilde0", &RunRecord::min_qtilde0},
    {"decay_rate", &RunRecord::decay_rate},
    {"r_squared", &RunRecord::r_squared},
    {"max_relative_increase", &RunRecord::max_relative_increase},
    {"convergence_time", &RunRecord::convergence_time},
    {"position_error", &RunRecord::position_error},
    {"velocity_error", &RunRecord::velocity_error},
    {"attitude_error_deg", &RunRecord::attitude_error_deg},
    {"body_rate_error", &RunRecord::body_rate_error},
    {"omega_tilde0", &RunRecord::omega_tilde0},
    {"omega_tilde0_bound", &RunRecord::omega_tilde0_bound},
    {"t_end", &RunRecord::t_end},
    {"converged_ratio", &RunRecord::converged_ratio},
    {"decay_rate_uncertainty", &RunRecord::decay_rate_uncertainty}};

// The generic claims' numeric columns (every controller; verify/generic_claims.hpp).
inline const std::pair<const char*, double RunRecord::*> kGenericNumericColumns[] = {
    {"recovery_ratio", &RunRecord::recovery_ratio},
    {"max_position_error", &RunRecord::max_position_error},
    {"max_velocity_error", &RunRecord::max_velocity_error},
    {"rms_position_error", &RunRecord::rms_position_error},
    {"rms_velocity_error", &RunRecord::rms_velocity_error},
    {"peak_rotor_speed", &RunRecord::peak_rotor_speed},
    {"time_at_rotor_limit", &RunRecord::time_at_rotor_limit},
    {"altitude_lost", &RunRecord::altitude_lost}};

/// The initial state of run `index` as the report lists it.
json initial_state_json(const MonteCarloConfig& mc, std::uint64_t index);
/// worst_runs: per claim of the model's claim set, failed runs first, then by value.
json worst_runs_json(const verify::CheckedModel& model, const MonteCarloConfig& mc, const std::vector<const RunRecord*>& done);
/// The per-run table (one array per column): enough to rebuild every aggregate (merge) and to plot.
json runs_table_json(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done);
/// rep["claim_set"] (the set's name, claims and sources) and rep["generic_claims"] (tallies, intervals,
/// distributions of the generic claims over the runs).
void add_generic_claims(const verify::CheckedModel& model, const std::vector<const RunRecord*>& done, json& rep);
}  // namespace quadsim::montecarlo::report_detail
