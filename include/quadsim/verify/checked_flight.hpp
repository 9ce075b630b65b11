// A flight with its claims attached: the verify-level counterpart of sim::FlightModel and sim::Simulator,
// and what `quadsim run`, `certify`, `montecarlo` and `compare` fly.
//
// sim flies a controller on a plant and notifies observers; which claims are checked is decided here:
// the claim set that the controller's registry line names (verify/claim_sets.hpp: Kang's Theorems 1/2,
// Lee's Propositions 1–3, or none of its own), and for every controller the generic claims
// (verify/generic_claims.hpp). Both types are immutable after construction except the simulator, which
// like sim::Simulator serves one thread at a time.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <variant>

#include "quadsim/sim/controllers.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/claim_sets.hpp"
#include "quadsim/verify/generic_claims.hpp"
#include "quadsim/verify/lee_monitor.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::verify {

#define QUADSIM_CLAIM_SET_TYPE_(E, name, C, S) , S
/// The claim set of each registered controller, in ControllerConfig::Type order (types may repeat).
using ClaimSetVariant = typename sim::detail::VariantOfRest<void QUADSIM_FOR_EACH_CONTROLLER(QUADSIM_CLAIM_SET_TYPE_)>::type;
#undef QUADSIM_CLAIM_SET_TYPE_

/// The claim set registered for a flight's controller (throws as the set's constructor).
ClaimSetVariant make_claim_set(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// An immutable flight model with the claim set of its controller and the generic claims' set-up;
/// shared between threads.
class CheckedModel {
 public:
  /// Builds the claim set, then the flight model (config errors first; see make_monitor_setup).
  CheckedModel(const sim::FlightSettings& flight, const ChecksConfig& checks);

  const sim::FlightModel& flight() const { return *flight_; }
  const std::shared_ptr<const sim::FlightModel>& flight_ptr() const { return flight_; }
  const sim::FlightSettings& config() const { return flight_->config(); }
  const ChecksConfig& checks() const { return checks_; }
  /// The controller's claim set.
  const ClaimSetVariant& claim_set() const { return claims_; }
  /// The claim set's name ("kang", "lee", "generic").
  const char* claim_set_name() const;
  /// What its claims' assumptions belong to, in words: "Theorem 2" (Kang), "the claim's proposition" (Lee).
  const char* statement_name() const;
  /// The number of the claim set's own claims, and the name of claim i (0 ≤ i < count), in report order.
  int own_claim_count() const;
  const char* own_claim_name(int i) const;
  /// Claim i of the set belongs to its theorem's statement; a larger value of claim i is worse.
  bool own_claim_in_statement(int i) const;
  bool own_claim_larger_is_worse(int i) const;
  /// The names a claim can be asked for by on this model: the set's own, then the generic claims'.
  std::vector<std::string> claim_names() const;
  /// The generic claims' set-up (every controller).
  const GenericClaimsSetup& generic_setup() const { return generic_; }
  /// Kang's monitor set-up (kang controller only, else nullptr).
  const KangClaimsSetup* monitor_setup() const;
  /// Lee's monitor set-up (lee controller only, else nullptr).
  const LeeClaimsSetup* lee_monitor_setup() const;

 private:
  std::shared_ptr<const sim::FlightModel> flight_;
  ChecksConfig checks_;
  ClaimSetVariant claims_;
  GenericClaimsSetup generic_;
};

/// A flight's result with its verdicts: `claims` the controller's own claim set's (empty for a set without
/// claims), `generic` the generic claims and metrics; the detail of Kang's or Lee's monitor (V's trace, the
/// conditions' values) in `monitor` / `lee`.
struct CheckedFlight : sim::FlightResult {
  ClaimsResult claims;
  ClaimsResult generic;
  FlightMetrics metrics;  ///< the generic claims' metrics (recovered with the status applied)
  std::optional<KangClaimsResult> monitor;
  std::optional<LeeClaimsResult> lee;
};

/// How a flight ended, in verify's terms.
FlightEnd to_flight_end(sim::FlightStatus s);

/// One simulator with the model's claims attached to every flight. One thread at a time.
class CheckedSimulator {
 public:
  explicit CheckedSimulator(std::shared_ptr<const CheckedModel> model)
      : model_(std::move(model)), sim_(model_->flight_ptr()) {}

  /// Flies from x0 with the claim set's observer (if it has claims) and the generic claims' observer
  /// first, then `extra` in order, in the world of `run_index` (sim::Simulator::fly); the log's V column is the claim set's value (Kang's V, else NaN).
  CheckedFlight fly(const sim::InitialStateConfig& x0, sim::TrajectoryLog* log = nullptr,
                    const sim::Observers& extra = {}, std::uint64_t run_index = 0);

  const CheckedModel& model() const { return *model_; }
  sim::Simulator& simulator() { return sim_; }

 private:
  template <class Set>
  CheckedFlight fly_with(const Set& set, const sim::InitialStateConfig& x0, sim::TrajectoryLog* log,
                         const sim::Observers& extra, std::uint64_t run_index);

  std::shared_ptr<const CheckedModel> model_;
  sim::Simulator sim_;
};

}  // namespace quadsim::verify
