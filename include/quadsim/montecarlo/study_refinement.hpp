// Rate refinement of a study's violations: is a study's "fails" the zero-order hold's, or the theorem's?
//
// Theorem 2 is a statement about the continuous-time closed loop, and the sample rate is none of its
// assumptions. A run inside the assumptions that fails a claim of the theorem's statement at the
// study's rate is flown again from its start at rate_hz × 2^k, k = 1..levels (rate_refinement.hpp: what
// changes, and why nothing else), and classified: sampled_data (the violation vanishes as the period
// shrinks: an effect of the hold, no counterexample), persists (a candidate counterexample of the
// continuous-time claim), inconclusive. A study whose violations all vanish is not a counterexample.
//
// Bounded: the first `max_runs` violating runs by index are refined (each costs 2 + 4 + ... + 2^levels
// base-rate flights). Taking the first by index makes a sharded study merge to the unsharded report:
// each of the study's first max_runs violations is among its own shard's first max_runs, so the union
// of the shards' refined runs, cut to the first max_runs by index, is the unsharded study's list.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/rate_refinement.hpp"

namespace quadsim::montecarlo {

/// The refinements a study flies by default (the CLI's --refine-rate and --refine-max).
inline constexpr int kStudyRefinementLevels = 3;
inline constexpr std::size_t kStudyRefinementMaxRuns = 20;

/// One refined run: its index, the claim refined (the first of the statement it fails inside), the result.
struct RefinedRun {
  std::uint64_t index = 0;
  std::string claim;
  RateRefinement refinement;
};

/// The runs a study refines: those with fails_inside(), in index order, at most max_runs; with the claim
/// index of the first claim of the statement each fails inside its assumptions.
std::vector<std::pair<std::uint64_t, int>> violations_to_refine(const std::vector<RunRecord>& records,
                                                                std::size_t max_runs);

/// Refines violations_to_refine(records, max_runs) with refine_rate (one flight per worker, runs in
/// parallel). Deterministic whatever `threads`. Preconditions: the Kang claim set (refine_rate's), and
/// 1 ≤ levels ≤ kMaxRefinementLevels within sim::kMaxControllerRateHz. `complete` is set false when
/// `stop` cut it short (the runs not refined are left out).
std::vector<RefinedRun> refine_violations(const verify::CheckedModel& model, const sim::FlightSettings& flight,
                                          const verify::ChecksConfig& checks, const MonteCarloConfig& mc,
                                          const std::vector<RunRecord>& records, int levels, std::size_t max_runs,
                                          unsigned threads, const std::atomic<bool>* stop, bool& complete);

/// One refined run as the report lists it: index, claim, kind, reason, the verdicts by rate in words.
nlohmann::json refined_run_json(const RefinedRun& r);

/// The report's `rate_refinement` from its listed runs (refined_run_json, any order: sorted by index and
/// cut to max_runs here), the study's count of runs inside with a failed claim, the levels and the base
/// rate: counts by kind, the continuous-time reading ("holds": every violation refined and every one
/// sampled_data; "fails": some persists; else "inconclusive") and its sentence.
nlohmann::json refinement_section(nlohmann::json runs, std::uint64_t violations, int levels, std::size_t max_runs,
                                  double base_rate_hz, bool complete);

/// A finished study's rate refinement into its report `rep` (build_report's): nothing when `levels` is 0
/// or no run inside the assumptions failed a claim; `rate_refinement.skipped` (with the reason) for a
/// claim set other than Kang's or when twice the rate is above sim::kMaxControllerRateHz; else the
/// section (refinement_section) and `verdict.rate_refinement`. Levels that would pass the highest rate
/// are dropped. `on_start(max_runs, violations, levels)`, when given, is told before flying.
void add_rate_refinement(nlohmann::json& rep, const verify::CheckedModel& model, const sim::FlightSettings& flight,
                         const verify::ChecksConfig& checks, const MonteCarloConfig& mc,
                         const std::vector<RunRecord>& records, int levels, std::size_t max_runs, unsigned threads,
                         const std::atomic<bool>* stop,
                         const std::function<void(std::size_t, std::uint64_t, int)>& on_start = {});

/// The shards' rate refinements as the unsharded study's, into `merged` (merge_checked_reports' report
/// of `shards`): the union of their refined runs, the first max_runs by index (file comment: why that is
/// the unsharded list); a shard's `skipped` is the merged report's.
void merge_rate_refinements(nlohmann::json& merged, const std::vector<nlohmann::json>& shards);

}  // namespace quadsim::montecarlo
