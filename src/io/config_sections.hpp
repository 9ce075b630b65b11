// The section parsers that config.cpp calls from other files of src/io (private to io).
#pragma once

#include <string>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"

namespace quadsim::io::detail {

/// A number as messages print it (io::format_number).
inline std::string fmt(double x) { return format_number(x); }

/// The PX4 parameters a config may set (PX4's names and units; MPC_TILTMAX_AIR in degrees as in PX4),
/// each bound to its field of Px4Params. Absent ones keep PX4's defaults (Px4Params::defaults_for).
/// Shared by the parser (config_controller.cpp) and the writer (config_json.cpp).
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
inline constexpr double kRadPerDeg = 3.14159265358979323846 / 180.0;

/// Section `controller` (config_controller.cpp): the type, rate and the chosen law's parameters,
/// validated against `vehicle` (Kang's gains against Theorem 2's conditions, the actuator's limits).
ControllerConfig parse_controller(const JsonObject& o, const model::VehicleParams& vehicle);

}  // namespace quadsim::io::detail
