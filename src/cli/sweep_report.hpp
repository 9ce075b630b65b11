// The sweep report (quadsim.sweep/1) outside `quadsim sweep`: its table, the merge of its shards, its CSV.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

namespace quadsim::cli {

/// The table `quadsim sweep` prints: per point its values, verdict, runs inside, statuses, the claims
/// failing inside and the generic claims with their 95 % intervals.
void print_sweep(std::ostream& os, const nlohmann::json& rep);

/// Shards of one sweep (`--shard K/M`) as the unsharded report: the points in grid order, `shard` left
/// out, complete when every point is there and complete. Throws std::runtime_error naming what differs
/// (another sweep, a shard twice); missing points are listed in `missing_points` (complete: false).
nlohmann::json merge_sweep_reports(const std::vector<nlohmann::json>& shards);

/// The sweep's points as CSV rows (one per point): the swept values, verdict, runs, inside, statuses,
/// fails inside per claim, the generic claims' fractions with their 95 % intervals, the worst run.
void write_sweep_csv(std::ostream& os, const nlohmann::json& rep);

}  // namespace quadsim::cli
