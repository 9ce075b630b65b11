#include "quadsim/verify/checked_flight.hpp"

#include <string>

#include "quadsim/util/config_error.hpp"

namespace quadsim::verify {

namespace {
/// Theorem 2 and Lee's propositions take the commanded wrench as applied: clipped rotors (a saturated
/// actuator) and lagging rotors (vehicle.rotor_dynamics) both break that.
bool wrench_applied_as_commanded(control::Actuator actuator, const model::VehicleParams& v) {
  return actuator == control::Actuator::Ideal && !v.rotor_dynamics.enabled;
}
}  // namespace

std::optional<KangClaimsSetup> make_monitor_setup(const sim::FlightSettings& c, const ChecksConfig& checks) {
  if (c.controller.type != sim::ControllerConfig::Type::Kang) return std::nullopt;
  const control::KangParams& k = c.controller.kang;
  KangGains g;
  g.K_v = k.K_v;
  g.K_x = k.K_x;
  g.K_i = k.K_i;
  g.k_q = k.k_q;
  g.lambda_q = k.lambda_q;
  g.lambda_u = k.lambda_u;
  g.K_omega = k.K_omega;
  g.inertia = c.vehicle.inertia;
  const int dim = g.position_mode() ? 9 : 6;
  Eigen::MatrixXd Q = checks.lyapunov_Q;
  if (Q.size() == 1) Q = Q(0, 0) * Eigen::MatrixXd::Identity(dim, dim);  // "lyapunov_Q": s ⇒ s I
  if (Q.size() > 0 && Q.rows() != dim)
    throw util::ConfigError("checks.lyapunov_Q", "must be " + std::to_string(dim) + "x" + std::to_string(dim) +
                                                     " for " + (dim == 9 ? "position" : "velocity") + " mode (got " +
                                                     std::to_string(Q.rows()) + "x" + std::to_string(Q.cols()) + ")");
  KangClaimsSetup m;
  try {
    m.certificate = certify(g, Q, c.vehicle.gravity);
  } catch (const std::invalid_argument& e) {
    throw util::ConfigError("controller", std::string("gains break the theorem's assumptions: ") + e.what());
  } catch (const std::runtime_error& e) {
    throw util::ConfigError("checks.lyapunov_Q", e.what());
  }
  m.checks = checks;
  m.inertia = c.vehicle.inertia;
  m.k_q = k.k_q;
  m.dt_shaping = c.dt_shaping.enabled;
  m.theory_law = k.attitude_mode != control::AttitudeMode::Paper;
  m.ideal_actuator = wrench_applied_as_commanded(k.actuator, c.vehicle);
  m.P.topLeftCorner(dim, dim) = m.certificate.P;
  const auto* steps = std::get_if<control::VelocityStepsReference>(&c.reference.position());
  m.smooth_reference = !(steps && steps->rise_time == 0.0 && steps->levels.size() > 1);
  return m;
}

std::optional<LeeClaimsSetup> make_lee_monitor_setup(const sim::FlightSettings& c, const ChecksConfig& checks) {
  if (c.controller.type != sim::ControllerConfig::Type::Lee) return std::nullopt;
  LeeClaimsSetup s;
  s.gains = c.controller.lee;
  s.vehicle = c.vehicle;
  s.checks = checks;
  s.ideal_actuator = wrench_applied_as_commanded(c.controller.lee.actuator, c.vehicle);
  return s;
}

CheckedModel::CheckedModel(const sim::FlightSettings& flight, const ChecksConfig& checks)
    : checks_(checks), monitor_(make_monitor_setup(flight, checks)), lee_monitor_(make_lee_monitor_setup(flight, checks)) {
  flight_ = std::make_shared<const sim::FlightModel>(flight);  // after the set-up: config errors first
}

FlightEnd to_flight_end(sim::FlightStatus s) {
  switch (s) {
    case sim::FlightStatus::Ok: return FlightEnd::Ok;
    case sim::FlightStatus::Diverged: return FlightEnd::Diverged;
    case sim::FlightStatus::SolverFailure: return FlightEnd::SolverFailure;
    case sim::FlightStatus::ControllerFailure: return FlightEnd::ControllerFailure;
  }
  return FlightEnd::SolverFailure;
}

void KangClaimsObserver::on_finish(const sim::FlightResult& result) {
  const sim::FinalErrors fe = sim::final_errors(result);
  result_ = monitor_.finish(to_flight_end(result.status), fe.position_error, fe.velocity_error, fe.attitude_error_deg,
                            fe.body_rate_error);
}

void LeeClaimsObserver::on_finish(const sim::FlightResult& result) {
  const sim::FinalErrors fe = sim::final_errors(result);
  result_ = monitor_.finish(to_flight_end(result.status), fe.position_error, fe.velocity_error, fe.attitude_error_deg,
                            fe.body_rate_error);
}

CheckedFlight CheckedSimulator::fly(const sim::InitialStateConfig& x0, sim::TrajectoryLog* log,
                                    const sim::Observers& extra) {
  CheckedFlight f;
  if (model_->lee_monitor_setup()) {
    LeeClaimsObserver lee(*model_->lee_monitor_setup());
    sim::Observers observers;
    observers.reserve(1 + extra.size());
    observers.push_back(&lee);
    observers.insert(observers.end(), extra.begin(), extra.end());
    if (log) log->set_value_source(nullptr);
    static_cast<sim::FlightResult&>(f) = sim_.fly(x0, log, observers);
    f.lee = lee.result();
    return f;
  }
  if (!model_->monitor_setup()) {
    if (log) log->set_value_source(nullptr);
    static_cast<sim::FlightResult&>(f) = sim_.fly(x0, log, extra);
    return f;
  }
  KangClaimsObserver claims(*model_->monitor_setup());
  sim::Observers observers;
  observers.reserve(1 + extra.size());
  observers.push_back(&claims);
  observers.insert(observers.end(), extra.begin(), extra.end());
  if (log) log->set_value_source(&claims);
  static_cast<sim::FlightResult&>(f) = sim_.fly(x0, log, observers);
  if (log) log->set_value_source(nullptr);  // `claims` ends here
  f.monitor = claims.result();
  return f;
}

}  // namespace quadsim::verify
