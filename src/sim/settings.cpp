#include "quadsim/sim/settings.hpp"

#include <cmath>

namespace quadsim::sim {

const char* to_string(ControllerConfig::Type type) {
  switch (type) {
    case ControllerConfig::Type::OpenLoop: return "open_loop";
    case ControllerConfig::Type::Kang: return "kang";
    case ControllerConfig::Type::Lee: return "lee";
    case ControllerConfig::Type::Px4: return "px4";
  }
  return "unknown";
}

long FlightSettings::samples() const { return std::lround(simulation.duration * controller.rate_hz); }
long FlightSettings::output_every() const { return std::lround(controller.rate_hz / simulation.output_rate_hz); }

}  // namespace quadsim::sim
