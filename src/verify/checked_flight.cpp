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
  m.world = c.world_departures();
  if (k.has_lead_term()) m.world.add("lead_term");  // the implementation's K_ω,d: not the certified law
  return m;
}

std::optional<LeeClaimsSetup> make_lee_monitor_setup(const sim::FlightSettings& c, const ChecksConfig& checks) {
  if (c.controller.type != sim::ControllerConfig::Type::Lee) return std::nullopt;
  LeeClaimsSetup s;
  s.gains = c.controller.lee;
  s.vehicle = c.vehicle;
  s.checks = checks;
  s.ideal_actuator = wrench_applied_as_commanded(c.controller.lee.actuator, c.vehicle);
  s.world = c.world_departures();
  return s;
}

ClaimSetVariant make_claim_set(const sim::FlightSettings& flight, const ChecksConfig& checks) {
  using Type = sim::ControllerConfig::Type;
  switch (flight.controller.type) {
#define QUADSIM_MAKE_CLAIM_SET_(E, name, C, S) \
  case Type::E:                                \
    return ClaimSetVariant(std::in_place_index<static_cast<std::size_t>(Type::E)>, flight, checks);
    QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_MAKE_CLAIM_SET_)
#undef QUADSIM_MAKE_CLAIM_SET_
  }
  throw std::invalid_argument("controller.type: unknown");
}

CheckedModel::CheckedModel(const sim::FlightSettings& flight, const ChecksConfig& checks)
    : checks_(checks), claims_(make_claim_set(flight, checks)), generic_(make_generic_claims_setup(flight, checks)) {
  flight_ = std::make_shared<const sim::FlightModel>(flight);  // after the set-up: config errors first
}

const char* CheckedModel::claim_set_name() const {
  return std::visit([](const auto& set) { return std::decay_t<decltype(set)>::kName; }, claims_);
}

const char* CheckedModel::statement_name() const {
  return std::visit([](const auto& set) { return std::decay_t<decltype(set)>::kStatement; }, claims_);
}

int CheckedModel::own_claim_count() const {
  return std::visit([](const auto& set) { return std::decay_t<decltype(set)>::count(); }, claims_);
}

const char* CheckedModel::own_claim_name(int i) const {
  return std::visit([i](const auto& set) { return std::decay_t<decltype(set)>::names()[i]; }, claims_);
}

bool CheckedModel::own_claim_in_statement(int i) const {
  return std::visit([i](const auto& set) { return std::decay_t<decltype(set)>::in_statement(i); }, claims_);
}

bool CheckedModel::own_claim_larger_is_worse(int i) const {
  return std::visit([i](const auto& set) { return std::decay_t<decltype(set)>::larger_is_worse(i); }, claims_);
}

std::vector<std::string> CheckedModel::claim_names() const {
  std::vector<std::string> names;
  std::visit(
      [&](const auto& set) {
        using Set = std::decay_t<decltype(set)>;
        for (int i = 0; i < Set::count(); ++i) names.emplace_back(Set::names()[i]);
      },
      claims_);
  for (const char* n : kGenericClaimNames) names.emplace_back(n);
  return names;
}

const KangClaimsSetup* CheckedModel::monitor_setup() const {
  const KangClaims* k = std::get_if<static_cast<std::size_t>(sim::ControllerConfig::Type::Kang)>(&claims_);
  return k ? &k->setup() : nullptr;
}

const LeeClaimsSetup* CheckedModel::lee_monitor_setup() const {
  const LeeClaims* l = std::get_if<static_cast<std::size_t>(sim::ControllerConfig::Type::Lee)>(&claims_);
  return l ? &l->setup() : nullptr;
}

FlightEnd to_flight_end(sim::FlightStatus s) {
  switch (s) {
    case sim::FlightStatus::Ok: return FlightEnd::Ok;
    case sim::FlightStatus::Diverged: return FlightEnd::Diverged;
    case sim::FlightStatus::SolverFailure: return FlightEnd::SolverFailure;
    case sim::FlightStatus::ControllerFailure: return FlightEnd::ControllerFailure;
    case sim::FlightStatus::Crashed: return FlightEnd::Crashed;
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

namespace {
void store_detail(CheckedFlight& f, const KangClaimsResult& r) { f.monitor = r; }
void store_detail(CheckedFlight& f, const LeeClaimsResult& r) { f.lee = r; }
}  // namespace

template <class Set>
CheckedFlight CheckedSimulator::fly_with(const Set& set, const sim::InitialStateConfig& x0, sim::TrajectoryLog* log,
                                         const sim::Observers& extra, std::uint64_t run_index) {
  CheckedFlight f;
  GenericClaimsObserver generic(model_->generic_setup());
  sim::Observers observers;
  observers.reserve(2 + extra.size());
  if constexpr (Set::kHasOwnClaims) {
    typename Set::Observer own = set.observer();
    observers.push_back(&own);
    observers.push_back(&generic);
    observers.insert(observers.end(), extra.begin(), extra.end());
    if (log) log->set_value_source(&own);
    static_cast<sim::FlightResult&>(f) = sim_.fly(x0, log, observers, run_index);
    if (log) log->set_value_source(nullptr);  // `own` ends here
    const typename Set::Detail detail = Set::detail(own);
    f.claims = set.claims(detail);
    store_detail(f, detail);
  } else {
    (void)set;
    observers.push_back(&generic);
    observers.insert(observers.end(), extra.begin(), extra.end());
    if (log) log->set_value_source(nullptr);
    static_cast<sim::FlightResult&>(f) = sim_.fly(x0, log, observers, run_index);
    f.claims.set = Set::kName;
  }
  f.generic = generic.result();
  f.metrics = generic.metrics();
  return f;
}

CheckedFlight CheckedSimulator::fly(const sim::InitialStateConfig& x0, sim::TrajectoryLog* log,
                                    const sim::Observers& extra, std::uint64_t run_index) {
  return std::visit([&](const auto& set) { return fly_with(set, x0, log, extra, run_index); }, model_->claim_set());
}

}  // namespace quadsim::verify
