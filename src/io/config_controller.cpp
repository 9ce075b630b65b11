// Section `controller` of a configuration: the type and rate, then the registered controller's own block
// (sim/controllers.hpp lists them; src/io/controllers/ parses and writes each), and the shared actuator key.
#include "config_sections.hpp"
#include "controllers.hpp"

#include <string>
#include <vector>

namespace quadsim::io::detail {

control::Actuator parse_actuator(const JsonObject& o, const model::VehicleParams& vehicle) {
  const std::string act = o.choice("actuator", {"ideal", "saturated"}, std::string("ideal"));
  if (act == "saturated" && !(vehicle.max_rotor_speed > 0))
    o.fail("actuator", "\"saturated\" needs vehicle.max_rotor_speed > 0");
  return act == "ideal" ? control::Actuator::Ideal : control::Actuator::Saturated;
}

const char* actuator_name(control::Actuator a) { return a == control::Actuator::Ideal ? "ideal" : "saturated"; }

ControllerConfig parse_controller(const JsonObject& o, const model::VehicleParams& vehicle) {
  ControllerConfig c;
#define QUADSIM_CONTROLLER_NAME_(E, name, C, S) #name,
  const std::string type = o.choice("type", {QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CONTROLLER_NAME_)});
#undef QUADSIM_CONTROLLER_NAME_
  c.rate_hz = o.positive("rate_hz", c.rate_hz);
  if (c.rate_hz > sim::kMaxControllerRateHz) o.fail("rate_hz", "must be <= 1e5 Hz (got " + fmt(c.rate_hz) + ")");
#define QUADSIM_PARSE_CONTROLLER_(E, name, C, S) \
  if (type == #name) {                        \
    c.type = ControllerConfig::Type::E;       \
    parse_params(o, vehicle, c.name);         \
  }
  QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_PARSE_CONTROLLER_)
#undef QUADSIM_PARSE_CONTROLLER_
  o.finish();
  return c;
}

nlohmann::json controller_json(const ControllerConfig& c) {
  nlohmann::json j;
  switch (c.type) {
#define QUADSIM_WRITE_CONTROLLER_(E, name, C, S) \
  case ControllerConfig::Type::E: j = params_json(c.name); break;
    QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_WRITE_CONTROLLER_)
#undef QUADSIM_WRITE_CONTROLLER_
  }
  j["type"] = to_string(c.type);
  j["rate_hz"] = c.rate_hz;
  return j;
}

}  // namespace quadsim::io::detail
