// One Monte-Carlo study at one point of a parameter space (sweep, margin): the document of the point
// (the config, then --set, then the point's own assignments), validated, with its model and sampler.
// Every point of a search flies the same montecarlo.seed (common random numbers: run i has the same
// start and the same world realisation at every point).
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"

namespace quadsim::cli {

/// A study as it will be flown.
struct StudyPoint {
  std::shared_ptr<const verify::CheckedModel> model;
  montecarlo::MonteCarloConfig mc;
  nlohmann::json resolved;  ///< the resolved config with its montecarlo section (no initial_state)
};

/// The study document of a search: the config (or the embedded default), --set, then -n and -s when given.
nlohmann::json search_base_document(const std::string& config, const std::string* n, const std::string* seed);

/// `base` with "key=value" assignments applied (as --set applies them) and the output rate fitted; an
/// assignment that cannot be applied is a ConfigError naming --vary and the point.
nlohmann::json point_document(const nlohmann::json& base, const std::vector<std::string>& assignments);

/// The study of a point document; a ConfigError naming `option` and the point ("the point KEY=V is not a
/// valid config: ...") when the document is not valid.
StudyPoint prepare_point(const nlohmann::json& doc, const std::string& source, const std::string& option,
                         const std::string& where);

/// A finite real number written in full by `text` (signed, exponent allowed), or a ConfigError naming
/// `option` and quoting `whole`.
double finite_number(const std::string& text, const std::string& option, const std::string& whole);

}  // namespace quadsim::cli
