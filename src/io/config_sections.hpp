// The section parsers that config.cpp calls from other files of src/io (private to io).
#pragma once

#include <string>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"

namespace quadsim::io::detail {

/// A number as messages print it (io::format_number).
inline std::string fmt(double x) { return format_number(x); }


/// Section `controller` (config_controller.cpp): the type, rate and the chosen law's parameters,
/// validated against `vehicle` (Kang's gains against Theorem 2's conditions, the actuator's limits).
ControllerConfig parse_controller(const JsonObject& o, const model::VehicleParams& vehicle);
/// The section written back (to_json): parse_controller(controller_json(c)) reproduces c.
nlohmann::json controller_json(const ControllerConfig& c);

}  // namespace quadsim::io::detail
