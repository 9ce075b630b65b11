// Per-flight monitors and verdicts on the paper's claims — SPEC §4 "Monitor", §6 D7, D14, D15, §7.
//
// At every controller sample: V = ½ ω̃_rᵀ I_f ω̃_r + 2 k_q (1 − q̃0) + eᵀ P e (34) with the certificate's
// P, ‖u_d‖ and q̃0. V may rise slightly between samples because of the zero-order hold; it jumps at the
// sign-rule flips of q̃ (D7), which are counted separately and excluded from the monotonicity check.
//
// MonitorSetup is immutable and shared by all threads; FlightMonitor is the per-run state (no
// allocation per sample).
#pragma once

#include <Eigen/Dense>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>

#include "quadsim/control/controller_io.hpp"
#include "quadsim/verify/certificate.hpp"
#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/decay_fit.hpp"

namespace quadsim::verify {

/// Everything the monitor needs that does not change during a flight.
struct MonitorSetup {
  Certificate certificate;
  ChecksConfig checks;
  Eigen::Vector3d inertia;           ///< I_f diagonal [kg m²]
  double k_q = 0.0;
  double gravity = 9.806;
  bool dt_shaping = false;           ///< reference.dt_shaping.enabled
  bool theory_law = false;           ///< attitude mode T or E (the law the theorem is about)
  bool ideal_actuator = false;
  bool smooth_reference = false;     ///< x_d is C⁴ (no raw velocity steps): the proof needs ẍ_d⁽³⁾, x_d⁽⁴⁾
  Eigen::Matrix<double, 9, 9> P = Eigen::Matrix<double, 9, 9>::Zero();  ///< certificate P, zero-padded
};

/// One claim's verdict: {holds, value, threshold}.
struct Verdict {
  bool holds = false;
  double value = std::numeric_limits<double>::quiet_NaN();
  double threshold = std::numeric_limits<double>::quiet_NaN();
};

struct MonitorResult {
  long samples = 0;
  double V0 = 0.0, V_final = 0.0;
  double min_ud_norm = std::numeric_limits<double>::infinity(), t_min_ud_norm = 0.0;
  double min_qtilde0 = std::numeric_limits<double>::infinity(), t_min_qtilde0 = 0.0;
  long increases = 0;                 ///< samples at which V rose (flip instants excluded)
  double max_relative_increase = 0.0; ///< largest (V_k − V_{k−1})/V_{k−1} among them
  double t_max_relative_increase = 0.0;
  long flips = 0;                     ///< sign-rule flips of q̃ (D7)
  DecayFit fit;                       ///< log V vs t from the last maximum of V to the floor
  double envelope_log_excess = 0.0;   ///< max of ln(V/V_peak) + γ_min (t − t_peak) after the peak
  double envelope_worst_ratio = 0.0;  ///< max V(t)/(V(0) e^{−γ t}) with the certified γ
  bool envelope_checked = false;      ///< γ > 0 (gain condition holds)
  double ud_min_dt_path = std::numeric_limits<double>::infinity();  ///< min ‖ẍ_d + g e_z‖ seen [m/s²]
  double omega_tilde0 = 0.0;          ///< ‖ω̃(0)‖ [rad/s]
  double convergence_time = std::numeric_limits<double>::quiet_NaN();  ///< last time an error exceeded its threshold
  // Verdicts (filled by finish()).
  Verdict ud_bounded_away_from_zero, qtilde0_bounded_away_from_zero, exponential_decay, lyapunov_nonincreasing,
      converged;
  // Theorem 2's assumptions for this flight.
  bool assumptions_hold = false, assume_dt = false, assume_gain = false, assume_omega = false, assume_law = false,
       assume_actuator = false, assume_smooth = false;
  double omega_tilde0_bound = 0.0;
  bool all_claims_hold() const;
};

class FlightMonitor {
 public:
  explicit FlightMonitor(const MonitorSetup& setup);

  /// Call once per controller sample, in order. Returns V at this sample.
  double observe(double t, const control::Diagnostics& diag);

  /// Verdicts from the flight's end state. `final_position_error` etc. from sim::final_errors.
  MonitorResult finish(bool flight_ok, double position_error, double velocity_error, double attitude_error_deg,
                       double body_rate_error);

 private:
  const MonitorSetup* setup_;
  math::AngleBound attitude_bound_;  ///< checks.converged_attitude_deg
  MonitorResult r_;
  LogLinearFit fit_;
  double V_prev_ = 0.0;
  double V_peak_ = -1.0, t_peak_ = 0.0;
  double ud_min_dt_path_sq_ = std::numeric_limits<double>::infinity();  ///< min ‖ẍ_d + g e_z‖²
  double log_V_peak_ = 0.0;                                         ///< ln V_peak_
  double log_V0_ = 0.0;                                             ///< ln V(0), once V(0) > 0
  double max_log_ratio_ = -std::numeric_limits<double>::infinity();  ///< max ln[V e^{γt} / V0]
  bool have_prev_ = false;
};

/// V (34) of one sample.
double lyapunov_value(const MonitorSetup& setup, const control::Diagnostics& diag);

/// `claims`, `lyapunov` and the top-level keys of summary.json for this result.
void add_to_summary(const MonitorSetup& setup, const MonitorResult& r, nlohmann::json& summary);

/// The names of the claims, in report order.
inline constexpr const char* kClaimNames[] = {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero",
                                              "exponential_decay", "lyapunov_nonincreasing", "converged"};
const Verdict& verdict(const MonitorResult& r, int claim_index);

}  // namespace quadsim::verify
