// `quadsim montecarlo --importance ce`: the rare-event estimate of each claim's failure probability by
// cross-entropy importance sampling (montecarlo/importance.hpp), as its own report
// "quadsim.importance/1". Registered on the montecarlo subcommand by cmd_montecarlo.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/montecarlo/batch.hpp"

namespace quadsim::cli {

/// The options of --importance as given on the command line (texts; checked by run_importance).
struct ImportanceArgs {
  std::string mode = "none";  ///< --importance: "none" (a plain study) or "ce"
  std::vector<std::string> claims;  ///< --claim (repeatable)
  std::string level_size, budget, rho, defensive, max_levels;
  CLI::Option *mode_opt = nullptr, *claim_opt = nullptr, *level_opt = nullptr, *budget_opt = nullptr, *rho_opt = nullptr,
              *defensive_opt = nullptr, *max_levels_opt = nullptr;
  /// The first --claim / --is-* option given, or nullptr (they need --importance ce).
  const char* tuning_option_given() const;
  /// --importance ce was asked for (after checking the mode's spelling: a usage error otherwise).
  bool enabled() const;
};

/// Registers --importance, --claim and --is-* on the montecarlo command.
void add_importance_options(CLI::App& montecarlo, ImportanceArgs& args);

/// What the montecarlo command resolved before flying: the config, its sampling and the options every
/// mode shares.
struct ImportanceStudy {
  std::string source;
  io::Config config;
  montecarlo::MonteCarloConfig mc;  ///< its sampler is the nominal distribution; its seed seeds the CE
  nlohmann::json resolved, notes, overrides;
  unsigned threads = 0;
  std::string output;
  bool quiet = false, progress = false, json = false;
};

/// Runs the estimate and writes its report. Exit 0; 3 when a flight inside the assumptions violated a
/// claim (a counterexample to Theorem 2); 2 for a bad option (named) before any flight; 130 when
/// interrupted (no report: an estimate is not resumable).
int run_importance(const ImportanceArgs& args, const ImportanceStudy& study);

}  // namespace quadsim::cli
