// Section `controller` with type "lee": the gains of Lee, Leok & McClamroch 2010
// (control/lee/lee_controller.hpp), read over LeeParams::scaled_from_paper(vehicle) and written back.
#include "../controllers.hpp"

namespace quadsim::io::detail {

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::LeeParams& p) {
  p = control::LeeParams::scaled_from_paper(vehicle);
  p.k_x = o.positive("k_x", p.k_x);
  p.k_v = o.positive("k_v", p.k_v);
  p.k_R = o.positive("k_R", p.k_R);
  p.k_Omega = o.positive("k_Omega", p.k_Omega);
  p.actuator = parse_actuator(o, vehicle);
}

nlohmann::json params_json(const control::LeeParams& p) {
  return {{"k_x", p.k_x}, {"k_v", p.k_v}, {"k_R", p.k_R}, {"k_Omega", p.k_Omega}, {"actuator", actuator_name(p.actuator)}};
}

}  // namespace quadsim::io::detail
