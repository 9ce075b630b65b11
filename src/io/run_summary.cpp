#include "quadsim/io/run_summary.hpp"

#include "quadsim/io/json_util.hpp"

#include <cmath>

namespace quadsim::io {

using nlohmann::json;

json flight_summary(const verify::CheckedFlight& r, const verify::CheckedModel& model, const Config& config) {
  json j;
  j["schema"] = "quadsim.run/2";
  j["status"] = sim::to_string(r.status);
  j["message"] = r.message;
  j["t_end"] = r.t_end;
  j["samples"] = r.samples;
  const model::StateVector& x = r.final_state;
  const sim::FinalErrors fe = sim::final_errors(r);
  j["final"] = {{"time", r.t_end},
                {"position", json_array(model::position_W(x))},
                {"velocity", json_array(model::velocity_W(x))},
                {"attitude", json_array(math::to_wxyz(model::attitude_WB(x)))},
                {"body_rate", json_array(model::body_rate_B(x))},
                {"tilt_deg", math::tilt_angle(model::attitude_WB(x)) * 180.0 / math::kPi},
                {"position_error", finite_or_null(fe.position_error)},
                {"velocity_error", finite_or_null(fe.velocity_error)},
                {"attitude_error_deg", finite_or_null(fe.attitude_error_deg)},
                {"body_rate_error", finite_or_null(fe.body_rate_error)}};
  const auto& ic = config.simulation.integrator;
  j["integrator"] = {{"type", ic.type == IntegratorConfig::Type::Cvode ? "cvode" : "rk4"},
                     {"steps", r.integrator.steps},
                     {"rhs_evals", r.integrator.rhs_evals},
                     {"error_test_fails", r.integrator.error_test_fails},
                     {"nonlinear_conv_fails", r.integrator.nonlinear_conv_fails},
                     {"periods", r.integrator.periods},
                     {"failed_at", finite_or_null(r.t_integrator_failure)},
                     {"fallback_periods", r.fallback_periods}};
  if (r.monitor && model.monitor_setup()) {
    verify::add_to_summary(*model.monitor_setup(), *r.monitor, j);
    j["certificate"] = verify::to_json(model.monitor_setup()->certificate);
  }
  if (r.lee && model.lee_monitor_setup()) verify::add_to_summary(*model.lee_monitor_setup(), *r.lee, j);
  // Every controller: its claim set's verdicts in the generic form, and the generic claims.
  j["claim_set"] = verify::to_json(r.claims);
  j["generic_claims"] = verify::to_json(r.generic);
  j["notes"] = config.notes;
  j["config"] = to_json(config);
  return j;
}

}  // namespace quadsim::io
