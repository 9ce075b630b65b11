// A study at one point of a parameter space (study_point.hpp).
#include "study_point.hpp"

#include <cmath>

#include "common.hpp"

namespace quadsim::cli {

nlohmann::json search_base_document(const std::string& config, const std::string* n, const std::string* seed) {
  nlohmann::json base = config.empty() ? io::parse_json_text(io::default_config_text()) : read_config_document(config);
  apply_overrides(base);
  if (base.is_object() && (!base.contains("montecarlo") || base["montecarlo"].is_object())) {
    if (n) base["montecarlo"]["n"] = numeric_option("--n", *n, 1, kMaxRuns);
    if (seed) base["montecarlo"]["seed"] = numeric_option("--seed", *seed, 0, kMaxSeed);
  }
  return base;
}

nlohmann::json point_document(const nlohmann::json& base, const std::vector<std::string>& assignments) {
  nlohmann::json doc = base;
  for (const std::string& a : assignments) {
    try {
      apply_assignment(doc, a);
    } catch (const io::ConfigError& e) {  // a point's value, not a --set of the command line
      throw io::ConfigError("--vary", "the point " + a + " cannot be set: " + e.rule());
    }
  }
  fit_output_rate(doc);
  return doc;
}

StudyPoint prepare_point(const nlohmann::json& doc, const std::string& source, const std::string& option,
                         const std::string& where) {
  io::Config config;
  StudyPoint p;
  try {
    config = io::parse_config(doc, source);
    p.mc = io::parse_montecarlo(doc, config.simulation.divergence);
    take_exact_seed(doc, p.mc);
  } catch (const io::ConfigError& e) {
    throw io::ConfigError(option, "the point " + where + " is not a valid config: " + e.what());
  }
  p.resolved = io::to_json(config);
  p.resolved.erase("initial_state");
  p.resolved["montecarlo"] = montecarlo::to_json(p.mc);
  p.model = make_model(config, source);
  return p;
}

double finite_number(const std::string& text, const std::string& option, const std::string& whole) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw io::ConfigError(option, "\"" + whole + "\": \"" + text + "\" is not a finite number");
  return v;
}

}  // namespace quadsim::cli
