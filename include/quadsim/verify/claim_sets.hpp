// The claim sets a controller can be judged by, beside the generic claims every flight gets: the one
// each controller's registry line names (sim/controllers.hpp, fourth column). A claim set is immutable
// after construction and shared by threads; its Observer is the per-run state.
//
// Each class provides: kName; its claims' names (names(), count()); a constructor from the flight
// settings and `checks` (throws util::ConfigError naming the field); and, if it has claims of its own,
//   using Observer, Detail;  Observer observer() const;  Detail detail(const Observer&) const;
//   ClaimsResult claims(const Detail&) const;   (the detail's verdicts as generic ClaimVerdicts)
// GenericClaimSet has none of its own (kHasOwnClaims false): its flights carry the generic claims only.
#pragma once

#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/claims.hpp"
#include "quadsim/verify/lee_monitor.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::verify {

/// The set-up of Kang's Theorem 1/2 monitor (certificate, thresholds, the configuration's assumptions),
/// or nullopt for another controller. Throws util::ConfigError naming `checks.lyapunov_Q` (wrong size, or
/// no certificate for that Q) or `controller` (gains outside the theorem's assumptions).
std::optional<KangClaimsSetup> make_monitor_setup(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// The Lee monitor's set-up (its gains, vehicle and checks' thresholds; ψ1 and e_xmax at
/// LeeConditionOptions' defaults), or nullopt for another controller.
std::optional<LeeClaimsSetup> make_lee_monitor_setup(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// The Theorem 1/2 monitor as an observer of the sampled loop: KangMonitor fed by the loop, its verdicts
/// taken at the flight's end, V (34) offered to trajectory.csv's V column.
class KangClaimsObserver final : public sim::FlightObserver {
 public:
  /// `setup` must outlive the observer. Starts a flight.
  explicit KangClaimsObserver(const KangClaimsSetup& setup) : setup_(&setup), monitor_(setup) {}

  /// Throws std::logic_error if the flight's controller is not Kang's (a wiring error).
  void on_sample(const sim::Sample& s) override {
    const control::KangDiagnostics* kang = s.detail.get<control::KangDiagnostics>();
    if (!kang) throw std::logic_error("KangClaimsObserver: the flight's controller is not the Kang controller");
    V_ = monitor_.observe(s.t, *kang);
  }
  void on_controller_failure(double t, const control::Diagnostics& diag) override {
    V_ = std::numeric_limits<double>::quiet_NaN();
    monitor_.observe_controller_failure(t, diag.ud_norm);
  }
  void on_finish(const sim::FlightResult& result) override;
  double logged_value() const override { return V_; }

  /// The verdicts, after on_finish.
  const KangClaimsResult& result() const { return result_; }
  const KangClaimsSetup& setup() const { return *setup_; }

 private:
  const KangClaimsSetup* setup_;
  KangMonitor monitor_;
  KangClaimsResult result_;
  double V_ = std::numeric_limits<double>::quiet_NaN();
};

/// Kang, Sadegh & Urschel's Theorems 1/2 (verify/monitor.hpp): ‖u_d‖ and q̃0 bounded away from zero,
/// exponential decay, V non-increasing (the proof's, not the theorem's), converged.
class KangClaims {
 public:
  static constexpr bool kHasOwnClaims = true;
  static constexpr const char* kName = "kang";
  /// What the set's assumptions belong to, in words ("inside Theorem 2's assumptions").
  static constexpr const char* kStatement = "Theorem 2";
  using Observer = KangClaimsObserver;
  using Detail = KangClaimsResult;
  /// Throws as make_monitor_setup.
  KangClaims(const sim::FlightSettings& flight, const ChecksConfig& checks);
  static constexpr int count() { return kClaimCount; }
  static constexpr const char* const* names() { return kClaimNames; }
  /// Claim i belongs to Theorem 2's statement (V's monotonicity belongs to its proof).
  static constexpr bool in_statement(int i) { return kTheorem2Claim[i]; }
  /// A larger verdict value of claim i is worse (min ‖u_d‖, min q̃0, decay rate: smaller is worse).
  static constexpr bool larger_is_worse(int i) { return i == kLyapunovNonincreasing || i == kConverged; }
  const KangClaimsSetup& setup() const { return setup_; }
  Observer observer() const { return Observer(setup_); }
  static Detail detail(const Observer& o) { return o.result(); }
  /// The verdicts as ClaimVerdicts (source "Thm 2", or "proof" for lyapunov_nonincreasing) and the metrics.
  ClaimsResult claims(const Detail& r) const;

 private:
  KangClaimsSetup setup_;
};

/// Lee, Leok & McClamroch's Propositions 1–3 (verify/lee_monitor.hpp).
class LeeClaims {
 public:
  static constexpr bool kHasOwnClaims = true;
  static constexpr const char* kName = "lee";
  static constexpr const char* kStatement = "the claim's proposition";
  using Observer = LeeClaimsObserver;
  using Detail = LeeClaimsResult;
  LeeClaims(const sim::FlightSettings& flight, const ChecksConfig& checks);
  static constexpr int count() { return kLeeClaimCount; }
  static constexpr const char* const* names() { return kLeeClaimNames; }
  static constexpr bool in_statement(int) { return true; }
  /// max Ψ, max ‖e_x‖ and the final-error ratio: larger is worse; the decay rate: smaller is worse.
  static constexpr bool larger_is_worse(int i) { return i != kLeeExponentialDecay; }
  const LeeClaimsSetup& setup() const { return setup_; }
  Observer observer() const { return Observer(setup_); }
  static Detail detail(const Observer& o) { return o.result(); }
  /// The verdicts as ClaimVerdicts (source the proposition) and the metrics.
  ClaimsResult claims(const Detail& r) const;

 private:
  LeeClaimsSetup setup_;
};

/// A controller without a theorem of its own (open loop, PX4): the generic claims only.
class GenericClaimSet {
 public:
  static constexpr bool kHasOwnClaims = false;
  static constexpr const char* kName = "generic";
  static constexpr const char* kStatement = "the generic claims";
  GenericClaimSet(const sim::FlightSettings&, const ChecksConfig&) {}
  static constexpr int count() { return 0; }
  static constexpr const char* const* names() { return nullptr; }
  static constexpr bool in_statement(int) { return false; }
  static constexpr bool larger_is_worse(int) { return true; }
};

}  // namespace quadsim::verify
