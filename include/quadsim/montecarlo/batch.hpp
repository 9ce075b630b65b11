// `quadsim montecarlo`: many flights from sampled initial conditions, per-run verdicts, one report.
// Sources: runner.cpp (flights, threads, shards, resume), report.cpp (aggregation and JSON), merge.cpp
// (shards into one report); the `montecarlo` section is parsed by io/montecarlo_config.hpp.
//
// Determinism: run i's initial condition depends only on (config, seed, i) (counter-based RNG); each
// worker thread owns one Simulator (one CVODE memory); results go into slot i. The report is built
// from the records in index order only, so it is byte-identical (timing aside) for any thread count
// and for any shard split once merged.
#pragma once

#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/montecarlo/sampler.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace quadsim::montecarlo {

/// The default study's sampling (configs/montecarlo_default.json): attitudes uniform on SO(3),
/// positions in the 2 m box [−1, 1]³ m, velocities in the 1 m/s ball, body rates in the 0.5 rad/s ball.
inline SamplerParams default_study_sampler() {
  SamplerParams s;
  s.position_min = Eigen::Vector3d::Constant(-1.0);
  s.position_max = Eigen::Vector3d::Constant(1.0);
  s.velocity_radius = 1.0;
  s.body_rate_radius = 0.5;
  return s;
}

/// Config section `montecarlo`. Every key defaults to the default study's value, so a missing section
/// (or `{"n": 20}`) samples what README says; a zero range must be asked for explicitly.
struct MonteCarloConfig {
  std::uint64_t n = 1000;
  std::uint64_t seed = 1;
  SamplerParams sampler = default_study_sampler();
  int worst_runs = 5;  ///< worst runs listed per claim
};

/// The `montecarlo` section of the resolved config (every key), as io::parse_montecarlo reads it.
nlohmann::json to_json(const MonteCarloConfig& mc);

/// What one flight contributes to the report (everything the aggregates need, so shards can merge).
struct RunRecord {
  std::uint64_t index = 0;
  bool done = false;
  std::string status;   ///< "ok", "diverged", "solver_failure", "controller_failure"
  std::string message;
  double tilt0_deg = 0, body_rate0 = 0, speed0 = 0;
  /// Theorem 2's assumptions: inside (all known and true), outside, or unknown (not evaluable).
  verify::Tristate assumptions = verify::Tristate::Unknown;
  bool inside() const { return assumptions == verify::Tristate::True; }
  static constexpr int kMaxClaims = verify::ClaimsResult::kMaxClaims;
  /// The claim set's claims, in its order (its names: verify::CheckedModel::claim_set; Kang's are
  /// verify::kClaimNames): the outcome, the verdict's value, and whether the run is inside that claim's
  /// assumptions (Kang: the run's `assumptions` for every claim; Lee: each proposition's).
  int claim_count = verify::kClaimCount;
  verify::Outcome claim[kMaxClaims] = {verify::Outcome::NotJudged, verify::Outcome::NotJudged, verify::Outcome::NotJudged,
                                       verify::Outcome::NotJudged, verify::Outcome::NotJudged, verify::Outcome::NotJudged,
                                       verify::Outcome::NotJudged, verify::Outcome::NotJudged};
  verify::Tristate claim_assumptions[kMaxClaims] = {verify::Tristate::Unknown, verify::Tristate::Unknown,
                                                    verify::Tristate::Unknown, verify::Tristate::Unknown,
                                                    verify::Tristate::Unknown, verify::Tristate::Unknown,
                                                    verify::Tristate::Unknown, verify::Tristate::Unknown};
  double claim_value[kMaxClaims] = {0, 0, 0, 0, 0, 0, 0, 0};
  /// Bit c set: claim c belongs to the theorem's (or proposition's) statement (Kang: verify::kTheorem2Claim).
  unsigned theorem_mask = 0b10111;
  /// The generic claims (verify::kGenericClaimNames order) and their metrics (verify/generic_claims.hpp).
  verify::Outcome generic[verify::kGenericClaimCount] = {verify::Outcome::NotJudged, verify::Outcome::NotJudged};
  double recovery_ratio = 0, max_position_error = 0, max_velocity_error = 0, rms_position_error = 0,
         rms_velocity_error = 0, peak_rotor_speed = 0, time_at_rotor_limit = 0, altitude_lost = 0;
  std::string not_judged;  ///< "claim: reason; ..." for the claims not judged
  std::string converged_quantity;  ///< the final error nearest to failing (its ratio is converged_ratio)
  /// Theorem 2's assumptions known false for this run, comma-separated in report order ("" inside or
  /// unknown; verify::theorem2_assumption_names), and those not evaluable.
  std::string failed_assumptions, unknown_assumptions;
  double min_ud_norm = 0, min_qtilde0 = 0, decay_rate = 0, r_squared = 0, max_relative_increase = 0;
  double convergence_time = 0, position_error = 0, velocity_error = 0, attitude_error_deg = 0, body_rate_error = 0;
  double omega_tilde0 = 0, omega_tilde0_bound = 0, t_end = 0, converged_ratio = 0, decay_rate_uncertainty = 0;
  long steps = 0, rhs_evals = 0;
  bool all_claims() const;  ///< every claim of the claim set holds
  bool generic_claims() const;  ///< every generic claim holds
  /// Every claim of the theorem's statement (theorem_mask; Kang: verify::kTheorem2Claim) holds.
  bool theorem2_claims() const;
  /// Some Theorem 2 claim fails (not judged is neither).
  bool theorem2_fails() const;
  /// Some claim of the statement fails while the run is inside that claim's assumptions (Kang: inside()
  /// and theorem2_fails()); fails_outside: some such claim fails while not inside its assumptions.
  bool fails_inside() const;
  bool fails_outside() const;
};

/// Flies run `index` with `sim` (one per thread). Never throws for a flight failure (it is recorded).
RunRecord fly_run(verify::CheckedSimulator& sim, const MonteCarloConfig& mc, std::uint64_t index);

/// The initial state of run `index` as the flight uses it.
sim::InitialStateConfig initial_state_of(const MonteCarloConfig& mc, std::uint64_t index);

/// How run_batch flies a study: worker threads, the shard, progress, an optional stop flag, and the runs
/// already flown (resume).
struct BatchOptions {
  unsigned threads = 0;           ///< 0: hardware cores
  std::uint64_t shard_index = 0;  ///< K−1 of --shard K/M
  std::uint64_t shard_count = 1;  ///< M
  bool progress = false;
  const std::atomic<bool>* stop = nullptr;
  /// Runs already flown (resume): records with done == true and an index in the shard are taken as
  /// they are and not flown again. Flights are independent (counter-based sampling, one simulator per
  /// worker), so the result equals an uninterrupted batch.
  const std::vector<RunRecord>* prior = nullptr;
};

/// The runs of one batch (its shard), whether every run was flown, and its wall and CPU time [s].
struct BatchResult {
  std::vector<RunRecord> records;  ///< the shard's slice, in index order (done == false: not run)
  bool complete = true;
  double wall_s = 0, cpu_s = 0;
  unsigned threads = 1;
};

/// Indices [begin, end) of shard k of m over n runs (contiguous, disjoint, covering).
std::pair<std::uint64_t, std::uint64_t> shard_range(std::uint64_t n, std::uint64_t k, std::uint64_t m);

BatchResult run_batch(const std::shared_ptr<const verify::CheckedModel>& model, const MonteCarloConfig& mc,
                      const BatchOptions& opt);

/// The report (schema "quadsim.montecarlo/2") from records; `timing` is the only non-deterministic part.
nlohmann::json build_report(const verify::CheckedModel& model, const nlohmann::json& resolved_config,
                            const MonteCarloConfig& mc, const std::vector<RunRecord>& records, bool complete,
                            std::uint64_t shard_index, std::uint64_t shard_count, const nlohmann::json& timing);

/// Records back from a report's per-run table (for merge).
std::vector<RunRecord> records_from_report(const nlohmann::json& report);

/// Throws std::runtime_error unless the reports are shards of one study (schema, seed, n, config hash,
/// shard count); the message names what differs.
void check_mergeable(const std::vector<nlohmann::json>& shards);

/// Merges shard reports of one study, flown with `model` and `mc` (read from the first report's config
/// by the caller, io::merge_reports), into the report a single run would have produced. Throws
/// std::runtime_error as check_mergeable, and for a shard given twice; missing shards are listed.
nlohmann::json merge_checked_reports(const std::vector<nlohmann::json>& shards, const verify::CheckedModel& model,
                                     const MonteCarloConfig& mc);

/// Nearest-rank summary of the finite values: {count, min, p1, p5, median, p95, max} ({count: 0} if none).
nlohmann::json distribution(std::vector<double> values);

/// FNV-1a 64 of the resolved config's canonical dump, as 16 hex digits.
std::string config_hash(const nlohmann::json& resolved);

}  // namespace quadsim::montecarlo
