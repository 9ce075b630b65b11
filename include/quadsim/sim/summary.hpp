// summary.json of one flight (`quadsim run`): status, final state and errors, integrator counts.
#pragma once

#include <nlohmann/json.hpp>

#include "quadsim/sim/simulation.hpp"

namespace quadsim::sim {

/// Final tracking errors; NaN when the controller has no reference (open loop).
struct FinalErrors {
  double position_error = 0.0;     ///< |x − x_d| [m]
  double velocity_error = 0.0;     ///< |v − v_d| [m/s]
  double attitude_error_deg = 0.0; ///< rotation angle of the full attitude error [deg]
  double body_rate_error = 0.0;    ///< |ω − ω_d| [rad/s]
};
FinalErrors final_errors(const FlightResult& r);

/// The summary document (schema "quadsim.run/2"), with `claims`, `lyapunov` and the certificate when
/// the model monitors the paper's claims.
nlohmann::json flight_summary(const FlightResult& r, const FlightModel& model);

}  // namespace quadsim::sim
