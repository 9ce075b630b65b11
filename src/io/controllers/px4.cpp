// Section `controller` with type "px4": the PX4 parameter names and units of the cascade
// (control/px4/px4_controller.hpp), read over Px4Params::defaults_for(vehicle) and written back.
#include "../controllers.hpp"
#include "../config_sections.hpp"

#include <stdexcept>

namespace quadsim::io::detail {

namespace {
constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

/// The PX4 parameters a config may set (PX4's names and units; MPC_TILTMAX_AIR in degrees as in PX4),
/// each bound to its field of Px4Params. Absent ones keep PX4's defaults (Px4Params::defaults_for).
struct Px4Key {
  const char* name;
  double* (*field)(control::Px4Params&);
};
inline const Px4Key kPx4Keys[] = {
    {"MPC_XY_P", [](control::Px4Params& p) { return &p.position.pos_p.x(); }},
    {"MPC_Z_P", [](control::Px4Params& p) { return &p.position.pos_p.z(); }},
    {"MPC_XY_VEL_P_ACC", [](control::Px4Params& p) { return &p.position.vel_p.x(); }},
    {"MPC_XY_VEL_I_ACC", [](control::Px4Params& p) { return &p.position.vel_i.x(); }},
    {"MPC_XY_VEL_D_ACC", [](control::Px4Params& p) { return &p.position.vel_d.x(); }},
    {"MPC_Z_VEL_P_ACC", [](control::Px4Params& p) { return &p.position.vel_p.z(); }},
    {"MPC_Z_VEL_I_ACC", [](control::Px4Params& p) { return &p.position.vel_i.z(); }},
    {"MPC_Z_VEL_D_ACC", [](control::Px4Params& p) { return &p.position.vel_d.z(); }},
    {"MPC_XY_VEL_MAX", [](control::Px4Params& p) { return &p.position.vel_max_xy; }},
    {"MPC_Z_VEL_MAX_UP", [](control::Px4Params& p) { return &p.position.vel_max_up; }},
    {"MPC_Z_VEL_MAX_DN", [](control::Px4Params& p) { return &p.position.vel_max_down; }},
    {"MC_ROLL_P", [](control::Px4Params& p) { return &p.attitude.p.x(); }},
    {"MC_PITCH_P", [](control::Px4Params& p) { return &p.attitude.p.y(); }},
    {"MC_YAW_P", [](control::Px4Params& p) { return &p.attitude.p.z(); }},
    {"MC_YAW_WEIGHT", [](control::Px4Params& p) { return &p.attitude.yaw_weight; }},
    {"MC_ROLLRATE_P", [](control::Px4Params& p) { return &p.rate.p.x(); }},
    {"MC_ROLLRATE_I", [](control::Px4Params& p) { return &p.rate.i.x(); }},
    {"MC_ROLLRATE_D", [](control::Px4Params& p) { return &p.rate.d.x(); }},
    {"MC_PITCHRATE_P", [](control::Px4Params& p) { return &p.rate.p.y(); }},
    {"MC_PITCHRATE_I", [](control::Px4Params& p) { return &p.rate.i.y(); }},
    {"MC_PITCHRATE_D", [](control::Px4Params& p) { return &p.rate.d.y(); }},
    {"MC_YAWRATE_P", [](control::Px4Params& p) { return &p.rate.p.z(); }},
    {"MC_YAWRATE_I", [](control::Px4Params& p) { return &p.rate.i.z(); }},
    {"MC_YAWRATE_D", [](control::Px4Params& p) { return &p.rate.d.z(); }},
};
}  // namespace

void parse_params(const JsonObject& o, const model::VehicleParams& vehicle, control::Px4Params& p) {
  p = control::Px4Params::defaults_for(vehicle);
  for (const Px4Key& k : kPx4Keys) {
    double* f = k.field(p);
    *f = o.nonnegative(k.name, *f);
  }
  // PX4 sets x and y together (MPC_XY_*): mirror them.
  p.position.pos_p.y() = p.position.pos_p.x();
  p.position.vel_p.y() = p.position.vel_p.x();
  p.position.vel_i.y() = p.position.vel_i.x();
  p.position.vel_d.y() = p.position.vel_d.x();
  const double tilt_deg = o.positive("MPC_TILTMAX_AIR", p.position.tilt_max / kRadPerDeg);
  if (tilt_deg > 180.0) o.fail("MPC_TILTMAX_AIR", "must be in (0, 180] degrees (got " + fmt(tilt_deg) + ")");
  p.position.tilt_max = tilt_deg * kRadPerDeg;
  if (p.attitude.yaw_weight > 1.0)
    o.fail("MC_YAW_WEIGHT", "must be in [0, 1] (got " + fmt(p.attitude.yaw_weight) + ")");
  p.actuator = parse_actuator(o, vehicle);
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    o.fail("", e.what());
  }
}

nlohmann::json params_json(const control::Px4Params& params) {
  control::Px4Params p = params;  // the key table binds mutable fields
  nlohmann::json k = {{"actuator", actuator_name(p.actuator)}, {"MPC_TILTMAX_AIR", p.position.tilt_max / kRadPerDeg}};
  for (const Px4Key& key : kPx4Keys) k[key.name] = *key.field(p);
  return k;
}

}  // namespace quadsim::io::detail
