// The config blocks of the registered controllers (registration 2 of 2; sim/controllers.hpp is the
// other): for each controller's Params, how section `controller` is read into it and written back.
// Each pair is defined in that controller's own file under src/io/controllers/. Private to io.
//
// parse_params reads the keys besides `type` and `rate_hz` from `o` (the section, whose unknown keys
// config_controller.cpp reports afterwards) into `p`, starting from the controller's defaults for
// `vehicle`, and validates them: a bad value throws util::ConfigError naming the key.
// params_json writes the same keys so that parse_params(params_json(p)) reproduces p.
// The same keys are described by configs/schema/controllers/<type>.schema.json (assembled into the
// shipped schema by tools/build_schema.py; tests/io/test_schema.cpp checks the two agree).
#pragma once

#include <nlohmann/json.hpp>

#include "quadsim/io/json_reader.hpp"
#include "quadsim/sim/settings.hpp"

namespace quadsim::io::detail {

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::OpenLoopParams& p);
nlohmann::json params_json(const control::OpenLoopParams& p);

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::KangParams& p);
nlohmann::json params_json(const control::KangParams& p);

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::LeeParams& p);
nlohmann::json params_json(const control::LeeParams& p);

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::Px4Params& p);
nlohmann::json params_json(const control::Px4Params& p);

/// `controller.actuator` ("ideal" or "saturated"; saturated needs vehicle.max_rotor_speed > 0) and its
/// spelling, shared by the controllers that have one.
control::Actuator parse_actuator(const JsonObject& o, const model::VehicleParams& vehicle);
const char* actuator_name(control::Actuator a);

}  // namespace quadsim::io::detail
