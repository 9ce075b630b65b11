// Section `montecarlo` of a configuration file: JSON → montecarlo::MonteCarloConfig, and the embedded
// default study (configs/montecarlo_default.json). Parsing lives in io, above montecarlo (LAYOUT).
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/sim/settings.hpp"

namespace quadsim::io {

/// Reads `document["montecarlo"]` (defaults when absent). Every sampled start must lie inside `limits`
/// (simulation.divergence of the same document): a range reaching outside is a ConfigError naming it.
montecarlo::MonteCarloConfig parse_montecarlo(const nlohmann::json& document, const sim::DivergenceLimits& limits);

/// The embedded default study (identical to configs/montecarlo_default.json).
const char* default_config_text();

/// Merges shard reports of one study into the report a single run would have produced: checks that they
/// belong together (montecarlo::check_mergeable), re-reads the study from the first report's `config`
/// and rebuilds the report from all the runs. Throws std::runtime_error (or ConfigError for a report
/// whose config does not parse).
nlohmann::json merge_reports(const std::vector<nlohmann::json>& shards);

}  // namespace quadsim::io
