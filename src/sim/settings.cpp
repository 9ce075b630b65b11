#include "quadsim/sim/settings.hpp"

#include <cmath>

namespace quadsim::sim {

const char* to_string(ControllerConfig::Type type) {
  switch (type) {
#define QUADSIM_CONTROLLER_NAME_(E, name, C, S) \
  case ControllerConfig::Type::E: return #name;
    QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CONTROLLER_NAME_)
#undef QUADSIM_CONTROLLER_NAME_
  }
  return "unknown";
}

long FlightSettings::samples() const { return std::lround(simulation.duration * controller.rate_hz); }
long FlightSettings::output_every() const { return std::lround(controller.rate_hz / simulation.output_rate_hz); }

}  // namespace quadsim::sim
