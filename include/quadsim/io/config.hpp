// The run configuration: JSON → validated, immutable structs (the key names are a contract).
//
// Top-level sections: vehicle, initial_state, simulation, controller, reference, checks, montecarlo.
// Every error names the JSON path, the rule and the value (ConfigError). Unknown keys are rejected.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/io/json_reader.hpp"
#include "quadsim/sim/settings.hpp"
#include "quadsim/verify/checked_flight.hpp"
#include "quadsim/verify/checks.hpp"

namespace quadsim::io {

// The flight settings (sim/settings.hpp) under io's names: the parsers below fill them.
using sim::ControllerConfig;
using sim::DivergenceLimits;
using sim::InitialStateConfig;
using sim::IntegratorConfig;
using sim::SimulationConfig;
using sim::to_string;

/// A whole configuration file: the flight (sim::FlightSettings, what sim flies) and the claims' checks
/// (verify::ChecksConfig, what verify judges), plus the remarks parsing made.
struct Config : sim::FlightSettings {
  verify::ChecksConfig checks;
  std::vector<std::string> notes;  ///< non-fatal remarks (e.g. a near-unit quaternion was normalised)
};

/// Parses and validates a configuration document. Throws ConfigError naming the offending path.
Config parse_config(const nlohmann::json& document, const std::string& source = "<config>");

/// Reads and parses a file; I/O and syntax problems are ConfigError too.
Config load_config(const std::string& path);

/// The JSON document of a config file with `"vehicle": "FILE"` replaced by that file's vehicle
/// section (path relative to the config), as load_config reads it; for callers that read other
/// sections (the `montecarlo` study) from the same document.
nlohmann::json load_config_document(const std::string& path);

/// The fully resolved configuration (defaults filled in): parse_config(to_json(c)) reproduces c.
nlohmann::json to_json(const Config& config);

/// The `simulation.integrator` section of to_json(Config), every key resolved.
nlohmann::json to_json(const IntegratorConfig& integrator);

/// The flight model of `config` with its claims monitor (verify::CheckedModel of its flight settings and
/// checks); throws ConfigError as verify::make_monitor_setup.
inline std::shared_ptr<const verify::CheckedModel> checked_model(const Config& config) {
  return std::make_shared<const verify::CheckedModel>(config, config.checks);
}

/// Reads a text file; throws ConfigError(path, "cannot read ...") on failure.
std::string read_text_file(const std::string& path);

}  // namespace quadsim::io
