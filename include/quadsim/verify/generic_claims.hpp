// The generic claims: what every controller is judged by, against the reference itself (x_r, v_r, level
// attitude), not against a controller's own shaped path, so that Kang (with DT shaping), Lee and PX4 are
// judged by one yardstick (docs/claim_sets.md):
//  * recovered — at the last sample every error against the reference is within checks' recovery bounds
//    (verify::RecoveryCriteria, the compare study's definition) and the flight ended ok.
//    value: the last sample's worst error as a fraction of its bound; threshold 1.
//  * tracking_error_bounded — practical stability: at every sample with t ≥ checks.tracking.settling_time,
//    ‖x − x_r‖ ≤ checks.tracking.position and ‖v − v_r‖ ≤ checks.tracking.velocity. value: the larger max
//    error's raw value (quantity names which), threshold: its radius.
// plus the metrics of verify/flight_metrics.hpp (min ‖u_d‖, altitude lost, peak commanded rotor speed, time
// at the rotor limit, control effort) and the RMS / max errors after settling.
//
// No theorem is behind these claims: they assume nothing, so every flight is `inside` them.
// Verdict rules: a solver failure judges nothing; a divergence or controller failure fails both claims
// (the flight did not end near the reference); a flight that ends before the settling time does not
// judge tracking_error_bounded.
#pragma once

#include "quadsim/control/reference.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/claims.hpp"
#include "quadsim/verify/flight_metrics.hpp"

namespace quadsim::verify {

/// Everything the generic claims need that does not change during a flight (immutable; shared by threads).
struct GenericClaimsSetup {
  control::Reference reference;   ///< the flight's reference (x_r, v_r, ψ_r)
  RecoveryCriteria recovery;      ///< `recovered`'s bounds
  TrackingThresholds tracking;    ///< `tracking_error_bounded`'s settling time and radii
  double max_rotor_speed = 0.0;   ///< Ω_max [rad/s] (time at the limit)
  double period = 0.0;            ///< controller period T [s]
};

/// The set-up of a flight's generic claims from its settings and checks.
GenericClaimsSetup make_generic_claims_setup(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// The generic claims' names, in report order.
inline constexpr int kGenericClaimCount = 2;
inline constexpr const char* kGenericClaimNames[kGenericClaimCount] = {"recovered", "tracking_error_bounded"};

/// The generic claims of one flight from its metrics (with tracking) and how it ended.
ClaimsResult judge_generic_claims(const GenericClaimsSetup& setup, const FlightMetrics& m, FlightEnd end, double t_end);

/// The generic claims as an observer of the sampled loop (a new one per flight; no allocation per sample).
class GenericClaimsObserver final : public sim::FlightObserver {
 public:
  /// `setup` must outlive the observer.
  explicit GenericClaimsObserver(const GenericClaimsSetup& setup)
      : setup_(&setup), metrics_(setup.reference, setup.recovery, setup.max_rotor_speed, setup.period) {
    metrics_.set_tracking(setup.tracking.settling_time);
  }
  void on_sample(const sim::Sample& s) override { metrics_.on_sample(s); }
  void on_finish(const sim::FlightResult& result) override;
  /// The verdicts and metrics, after on_finish.
  const ClaimsResult& result() const { return result_; }
  /// The raw metrics (recovered and recovery_time with the flight's status applied), after on_finish.
  const FlightMetrics& metrics() const { return final_; }

 private:
  const GenericClaimsSetup* setup_;
  FlightMetricsObserver metrics_;
  FlightMetrics final_;
  ClaimsResult result_;
};

}  // namespace quadsim::verify
