// Thresholds of the per-flight verdicts — config section `checks` (issue 4). SI units.
#pragma once

#include <Eigen/Dense>
#include <limits>

namespace quadsim::verify {

/// Thresholds of the generic `tracking_error_bounded` claim (config `checks.tracking`): after the settling
/// time, every sample's errors against the reference stay within the radii (practical stability).
struct TrackingThresholds {
  double settling_time = 5.0;  ///< the claim judges the samples with t ≥ this [s]
  double position = 0.5;       ///< ‖x − x_r‖ radius [m]
  double velocity = 0.5;       ///< ‖v − v_r‖ radius [m/s]
};

/// Thresholds and options of the claim checks (the config's `checks` section); units on each field.
struct ChecksConfig {
  Eigen::MatrixXd lyapunov_Q;          ///< Q of (35); empty ⇒ identity of the mode's dimension
  double min_ud_norm = 0.1;            ///< ‖u_d‖ bounded away from zero: min ‖u_d‖ ≥ this [m/s²]
  double min_qtilde0 = 0.05;           ///< q̃0 bounded away from zero: min q̃0 ≥ this
  /// δ and q_min of Theorem 2's ‖ω̃(0)‖ bound (certificate.hpp omega_tilde_bound), i.e. what the
  /// theorem is asked to guarantee; NaN ⇒ the claim thresholds above. Separate keys so that a claim's
  /// threshold can be moved without moving the assumption region (the detectors' negative controls).
  double omega_bound_min_ud_norm = std::numeric_limits<double>::quiet_NaN();
  double omega_bound_min_qtilde0 = std::numeric_limits<double>::quiet_NaN();
  double bound_ud_norm() const { return omega_bound_min_ud_norm == omega_bound_min_ud_norm ? omega_bound_min_ud_norm : min_ud_norm; }
  double bound_qtilde0() const { return omega_bound_min_qtilde0 == omega_bound_min_qtilde0 ? omega_bound_min_qtilde0 : min_qtilde0; }
  double min_decay_rate = 0.05;        ///< fitted decay rate of V ≥ this [1/s]
  double min_fit_r_squared = 0.0;      ///< optional extra: the log-linear fit of V must be at least this good
  double decay_envelope_factor = 10.0; ///< C of V(t) ≤ C V(t_peak) e^{−min_decay_rate (t − t_peak)}
  double lyapunov_floor = 1e-6;        ///< V below this is sampling (ZOH) noise: a DT start at rest reaches ~1e-7; the fit stops there
  double lyapunov_rise_tolerance = 0.01;  ///< largest relative sample-to-sample rise of V allowed (ZOH)
  double envelope_tolerance = 1e-6;    ///< relative slack of the envelope V ≤ V(0) e^{−γ t}
  double converged_position = 0.01;    ///< final |x − x_d| [m]
  double converged_velocity = 0.01;    ///< final |v − v_d| [m/s]
  double converged_attitude_deg = 1.0; ///< final full attitude error (incl. heading) [deg]
  double converged_body_rate = 0.01;   ///< final |ω − ω_d| [rad/s]
  /// The generic claims' thresholds (every controller). Written to the resolved config only when the
  /// config gives `checks.tracking`, so that configs without it resolve (and hash) as before.
  TrackingThresholds tracking;
  bool tracking_given = false;
};

}  // namespace quadsim::verify
