// The terminal tables of each report kind, shared by the command that writes the report and `quadsim show`.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

namespace quadsim::cli {

/// quadsim.compare/1: one row per configuration (recovered, by tilt, effort, rotor use).
void print_compare(std::ostream& os, const nlohmann::json& rep, const std::string& path);
/// quadsim.importance/1: per claim the estimate, its CV and intervals, the flights, the diagnostics.
void print_importance_report(std::ostream& os, const nlohmann::json& rep, const std::string& path);
/// quadsim.margin/1: the points decided, the status, the bracket and the confidence statement.
void print_margin(std::ostream& os, const nlohmann::json& rep);

}  // namespace quadsim::cli
