// `quadsim montecarlo --until-bound P`: fly the study in blocks of a schedule fixed in advance until the
// alpha-spending upper bound on the failure probability inside the assumptions (verify::sequential_upper,
// statistics.hpp) is below P, a run inside fails, or the cap is reached; the report's "until_bound".
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <string>

#include "quadsim/montecarlo/batch.hpp"

namespace quadsim::cli {

/// A probability option (--until-bound, --confidence): a decimal number strictly inside (0, 1), else
/// io::ConfigError naming `option`.
double probability_option(const std::string& option, const std::string& text);

/// What --until-bound asks for: the target P, the confidence C and the cap on the runs.
struct UntilBound {
  double target, confidence;
  std::uint64_t cap;
};

/// The rule an interrupted study's report stored (its "until_bound": target, confidence, cap), checked;
/// io::ConfigError naming --resume and `source` if it is not a valid rule.
UntilBound stored_until_bound(const nlohmann::json& until, const std::string& source);

/// Flies `mc` in blocks (runs 0..n_j−1, look j after min(100·2^(j−1), cap) runs) until bound.target is
/// reached, a run inside fails, the cap is reached or the flights are interrupted (opt.stop). Runs in
/// opt.prior (resume) are taken, not flown again, so a resumed study equals the uninterrupted one. Sets mc.n
/// to the runs flown; returns their batch (wall and CPU time summed over the looks) and the report's
/// "until_bound" section in `until` (its "text" only after a completed look).
montecarlo::BatchResult run_until_bound(const std::shared_ptr<const verify::CheckedModel>& model, montecarlo::MonteCarloConfig& mc,
                                        montecarlo::BatchOptions opt, const UntilBound& bound, nlohmann::json& until);

/// Adds `until` to the study report `rep` and, when it has a bound in words, makes the verdict's bound the
/// sequential one (the fixed-n upper_95 assumes n was fixed in advance).
void add_until_bound(nlohmann::json& rep, const nlohmann::json& until, double confidence);

}  // namespace quadsim::cli
