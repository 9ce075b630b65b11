// A flight with its claims monitor attached: the verify-level counterpart of sim::FlightModel and
// sim::Simulator, and what `quadsim run`, `certify`, `montecarlo` and `compare` fly.
//
// sim flies a controller on a plant and notifies observers; which claims are checked is decided here:
// for the Kang controller the Theorem 1/2 monitor (verify/monitor.hpp) with the certificate of its
// gains; for the Lee controller the monitor of its Propositions 1–3 (verify/lee_monitor.hpp); for the
// others (open loop, PX4: no theorem) no claims monitor. Both types are immutable after construction except the simulator, which
// like sim::Simulator serves one thread at a time.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>

#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/lee_monitor.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::verify {

/// The claims-monitor set-up of a flight: Kang's certificate and thresholds, or nullopt for a
/// controller without the paper's claims. Throws util::ConfigError naming `checks.lyapunov_Q` (wrong
/// size, or no certificate for that Q) or `controller` (gains outside the theorem's assumptions).
std::optional<KangClaimsSetup> make_monitor_setup(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// The Lee monitor's set-up of a flight (its gains, vehicle and checks' thresholds; ψ1 and e_xmax at
/// LeeConditionOptions' defaults), or nullopt for another controller.
std::optional<LeeClaimsSetup> make_lee_monitor_setup(const sim::FlightSettings& flight, const ChecksConfig& checks);

/// An immutable flight model with the claims monitor set-up of its controller; shared between threads.
class CheckedModel {
 public:
  /// Builds the flight model and the monitor set-up (see make_monitor_setup for what it throws).
  CheckedModel(const sim::FlightSettings& flight, const ChecksConfig& checks);

  const sim::FlightModel& flight() const { return *flight_; }
  const std::shared_ptr<const sim::FlightModel>& flight_ptr() const { return flight_; }
  const sim::FlightSettings& config() const { return flight_->config(); }
  const ChecksConfig& checks() const { return checks_; }
  /// The certificate and thresholds of the claims monitor (kang controller only).
  const std::optional<KangClaimsSetup>& monitor_setup() const { return monitor_; }
  /// The set-up of the Lee monitor (lee controller only).
  const std::optional<LeeClaimsSetup>& lee_monitor_setup() const { return lee_monitor_; }

 private:
  std::shared_ptr<const sim::FlightModel> flight_;
  ChecksConfig checks_;
  std::optional<KangClaimsSetup> monitor_;
  std::optional<LeeClaimsSetup> lee_monitor_;
};

/// A flight's result with the claims monitor's verdicts (monitor: Kang's, lee: Lee's; empty otherwise).
struct CheckedFlight : sim::FlightResult {
  std::optional<KangClaimsResult> monitor;
  std::optional<LeeClaimsResult> lee;
};

/// The Theorem 1/2 monitor as an observer of the sampled loop: KangMonitor fed by the loop, its
/// verdicts taken at the flight's end, V (34) offered to trajectory.csv's V column.
class KangClaimsObserver final : public sim::FlightObserver {
 public:
  /// `setup` must outlive the observer. Starts a flight: any previous flight's state is dropped.
  explicit KangClaimsObserver(const KangClaimsSetup& setup) : setup_(&setup), monitor_(setup) {}

  /// Throws std::logic_error if the flight's controller is not Kang's (make_monitor_setup gives no set-up
  /// for another controller, so this is a wiring error).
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

/// How a flight ended, in verify's terms.
FlightEnd to_flight_end(sim::FlightStatus s);

/// One simulator with the model's claims monitor attached to every flight. One thread at a time.
class CheckedSimulator {
 public:
  explicit CheckedSimulator(std::shared_ptr<const CheckedModel> model)
      : model_(std::move(model)), sim_(model_->flight_ptr()) {}

  /// Flies from x0 with the claims monitor (if any) as the first observer, then `extra` in order; the
  /// log's V column is the monitor's V.
  CheckedFlight fly(const sim::InitialStateConfig& x0, sim::TrajectoryLog* log = nullptr,
                    const sim::Observers& extra = {});

  const CheckedModel& model() const { return *model_; }
  sim::Simulator& simulator() { return sim_; }

 private:
  std::shared_ptr<const CheckedModel> model_;
  sim::Simulator sim_;
};

}  // namespace quadsim::verify
