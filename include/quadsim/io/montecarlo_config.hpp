// Section `montecarlo` of a configuration file: JSON → montecarlo::MonteCarloConfig, and the embedded
// default study (configs/montecarlo_default.json). Parsing lives in io, above montecarlo (LAYOUT).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/io/config.hpp"

#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/sim/settings.hpp"

namespace quadsim::io {

/// Reads `document["montecarlo"]` (defaults when absent). Every sampled start must lie inside `limits`
/// (simulation.divergence of the same document): a range reaching outside is a ConfigError naming it.
montecarlo::MonteCarloConfig parse_montecarlo(const nlohmann::json& document, const sim::DivergenceLimits& limits);

/// montecarlo.seed's range.
inline constexpr std::uint64_t kMaxSeed = std::uint64_t{1} << 62;

/// The seed exactly as the document states it. parse_montecarlo reads numbers through a double, which
/// cannot hold every integer above 2^53; the report must record (and the sampler use) the seed given.
void take_exact_seed(const nlohmann::json& doc, montecarlo::MonteCarloConfig& mc);

/// For montecarlo and compare, which write no trajectory: when simulation.output_rate_hz (given or the
/// default 100 Hz) does not divide controller.rate_hz by an integer, sets it to controller.rate_hz in `doc`
/// and returns a note saying so; else changes nothing and returns "".
std::string fit_output_rate(nlohmann::json& doc);

/// A Monte-Carlo study read from its config document (overrides, n and seed already in it).
struct StudyDocument {
  Config config;                   ///< the flights' settings and checks
  montecarlo::MonteCarloConfig mc;  ///< the sampling, with the seed exactly as stated (take_exact_seed)
  nlohmann::json resolved;         ///< the config the report records: every default filled, no initial_state
  std::vector<std::string> notes;  ///< remarks for the report: an output rate fitted, an initial_state ignored
};

/// The study of `doc` (a montecarlo or a shard of one): fit_output_rate, parse_config, parse_montecarlo,
/// take_exact_seed, and the resolved config without initial_state (a study samples its own initial
/// states). Throws ConfigError naming the field, with `source` as its file.
StudyDocument parse_study(nlohmann::json doc, const std::string& source);

/// The embedded default study (identical to configs/montecarlo_default.json).
const char* default_config_text();

/// Merges shard reports of one study into the report a single run would have produced: checks that they
/// belong together (montecarlo::check_mergeable), re-reads the study from the first report's `config`
/// and rebuilds the report from all the runs. Throws std::runtime_error (or ConfigError for a report
/// whose config does not parse).
nlohmann::json merge_reports(const std::vector<nlohmann::json>& shards);

}  // namespace quadsim::io
