// SPEC.md §2 "Sampling": controller at t_k with zero-order hold, integrator restarted every period.
#include "quadsim/sim/simulation.hpp"

#include <cmath>
#include <sstream>

namespace quadsim::sim {

const char* to_string(FlightStatus s) {
  switch (s) {
    case FlightStatus::Ok: return "ok";
    case FlightStatus::Diverged: return "diverged";
    case FlightStatus::SolverFailure: return "solver_failure";
    case FlightStatus::ControllerFailure: return "controller_failure";
  }
  return "unknown";
}

namespace {

ControllerVariant make_controller(const io::Config& c, const model::QuadrotorPlant& plant) {
  switch (c.controller.type) {
    case io::ControllerConfig::Type::OpenLoop:
      return control::OpenLoopController(plant, c.controller.rotor_speeds);
    case io::ControllerConfig::Type::Kang:
      return control::KangController(plant, c.controller.kang, c.reference, c.dt_shaping, 1.0 / c.controller.rate_hz);
  }
  throw std::invalid_argument("controller.type: unknown");
}

std::variant<CvodeIntegrator, Rk4Integrator> make_integrator(const FlightModel& m) {
  const auto& ic = m.config().simulation.integrator;
  if (ic.type == io::IntegratorConfig::Type::Cvode)
    return std::variant<CvodeIntegrator, Rk4Integrator>(std::in_place_index<0>, m.plant(), ic.cvode);
  return std::variant<CvodeIntegrator, Rk4Integrator>(std::in_place_index<1>, m.plant(), ic.rk4_substeps);
}

/// Why a state is not admissible, or nullptr.
const char* divergence_reason(const model::StateVector& x, const io::DivergenceLimits& lim) {
  if (!x.allFinite()) return "state is not finite";
  if (model::position_W(x).norm() > lim.max_position) return "|x| exceeds simulation.divergence.max_position";
  if (model::velocity_W(x).norm() > lim.max_velocity) return "|v| exceeds simulation.divergence.max_velocity";
  if (model::body_rate_B(x).norm() > lim.max_body_rate) return "|w| exceeds simulation.divergence.max_body_rate";
  return nullptr;
}

template <class Controller, class Integrator>
FlightResult run_loop(const FlightModel& m, const Controller& ctrl, Integrator& integ,
                      const io::InitialStateConfig& x0, TrajectoryLog* log) {
  const io::Config& c = m.config();
  const double T = 1.0 / c.controller.rate_hz;
  const long N = c.samples();
  const long every = c.output_every();

  FlightResult res;
  integ.reset_stats();
  model::StateVector x = model::make_state(x0.position_W, x0.velocity_W, x0.attitude_WB, x0.body_rate_B);
  model::normalize_attitude(x);
  typename Controller::State cs = ctrl.initial_state(x, 0.0);
  control::ControlOutput out;
  control::Diagnostics diag;
  if (log) {
    log->clear();
    log->reserve(static_cast<std::size_t>(N / every + 2));
  }

  for (long k = 0;; ++k) {
    const double t = k * T;  // k T, not a running sum: no drift over long flights
    model::normalize_attitude(x);
    res.t_end = t;
    if (const char* why = divergence_reason(x, c.simulation.divergence)) {
      res.status = FlightStatus::Diverged;
      std::ostringstream msg;
      msg << why << " at t = " << t << " s";
      res.message = msg.str();
      break;
    }
    if (k == N) {
      // Final sample: evaluate the controller for the diagnostics only (nothing is applied).
      ctrl.update(t, x, cs, out, diag);
      if (log) log->append(t, x, out, diag, std::nan(""));
      break;
    }
    if (!ctrl.update(t, x, cs, out, diag)) {
      res.status = FlightStatus::ControllerFailure;
      std::ostringstream msg;
      msg << "controller failed at t = " << t << " s: desired thrust |u_d| = " << diag.ud_norm
          << " m/s^2 below 1e-9 (SPEC step 3)";
      res.message = msg.str();
      break;
    }
    res.samples = k + 1;
    if (log && k % every == 0) log->append(t, x, out, diag, std::nan(""));
    const StepResult step = integ.advance(x, out.plant, t, t + T);
    if (!step.ok) {
      res.status = FlightStatus::SolverFailure;
      std::ostringstream msg;
      msg << "integrator failed on [" << t << ", " << t + T << "] s: " << cvode_flag_message(step.flag);
      const std::string detail = integ.last_error();
      if (!detail.empty()) msg << " — " << detail;
      res.message = msg.str();
      break;
    }
    if (integ.stats().steps > c.simulation.max_total_steps) {
      res.status = FlightStatus::SolverFailure;
      std::ostringstream msg;
      msg << "step budget simulation.max_total_steps = " << c.simulation.max_total_steps << " exceeded at t = "
          << t + T << " s";
      res.message = msg.str();
      res.t_end = t + T;
      break;
    }
  }
  res.final_state = x;
  res.final_diagnostics = diag;
  res.integrator = integ.stats();
  return res;
}

}  // namespace

FlightModel::FlightModel(io::Config config)
    : config_(std::move(config)), plant_(config_.vehicle), controller_(make_controller(config_, plant_)) {}

Simulator::Simulator(std::shared_ptr<const FlightModel> model)
    : model_(std::move(model)), integrator_(make_integrator(*model_)) {}

FlightResult Simulator::fly(const io::InitialStateConfig& x0, TrajectoryLog* log) {
  return std::visit(
      [&](const auto& ctrl) {
        return std::visit([&](auto& integ) { return run_loop(*model_, ctrl, integ, x0, log); }, integrator_);
      },
      model_->controller());
}

}  // namespace quadsim::sim
