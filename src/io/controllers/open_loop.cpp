// Section `controller` with type "open_loop": the held rotor speeds (control/open_loop.hpp).
#include "../controllers.hpp"
#include "../config_sections.hpp"

#include <string>

#include "quadsim/io/json_util.hpp"

namespace quadsim::io::detail {

void parse_params(const JsonObject& o, const model::VehicleParams&, control::OpenLoopParams& p) {
  p.rotor_speeds = o.vector("rotor_speeds", 4);
  for (int i = 0; i < 4; ++i)
    if (p.rotor_speeds[i] < 0)
      throw ConfigError(o.child_path("rotor_speeds") + "[" + std::to_string(i) + "]",
                        "must be >= 0 rad/s (got " + fmt(p.rotor_speeds[i]) + ")");
}

nlohmann::json params_json(const control::OpenLoopParams& p) { return {{"rotor_speeds", json_array(p.rotor_speeds)}}; }

}  // namespace quadsim::io::detail
