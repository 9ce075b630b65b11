// The verdict rules that Kang's monitor (monitor.cpp) and Lee's (lee_monitor.cpp) share: the final-error
// check of `converged` and the decay claim judged from a fit from the peak. Private to verify.
#pragma once

#include <cmath>
#include <limits>

#include "quadsim/verify/checks.hpp"
#include "quadsim/verify/decay_fit.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::verify::detail {

inline Outcome holds_if(bool ok) { return ok ? Outcome::Holds : Outcome::Fails; }
inline Verdict not_judged(double value, double threshold, const char* why) { return {Outcome::NotJudged, value, threshold, why}; }

/// The final errors against checks' converged_* thresholds. `worst` is the one nearest to failing (the
/// largest error / threshold; NaN counts as infinitely far), so a verdict's value names the error that failed.
struct FinalErrorCheck {
  bool all_within = true;
  int worst = 0;            ///< index into kNames
  double worst_ratio = -1.0;
  double err[4] = {0, 0, 0, 0}, thr[4] = {0, 0, 0, 0};
  static constexpr const char* kNames[4] = {"position_error", "velocity_error", "attitude_error_deg", "body_rate_error"};
};

/// Position [m], velocity [m/s], attitude [deg] and body-rate [rad/s] errors at the end of a flight.
inline FinalErrorCheck check_final_errors(const ChecksConfig& c, double pos, double vel, double att_deg, double rate) {
  FinalErrorCheck f;
  const double errs[4] = {pos, vel, att_deg, rate};
  const double thrs[4] = {c.converged_position, c.converged_velocity, c.converged_attitude_deg, c.converged_body_rate};
  for (int i = 0; i < 4; ++i) {
    f.err[i] = errs[i];
    f.thr[i] = thrs[i];
    const double ratio = std::isnan(errs[i]) ? std::numeric_limits<double>::infinity() : errs[i] / thrs[i];
    f.all_within = f.all_within && errs[i] <= thrs[i];
    if (ratio > f.worst_ratio) {
      f.worst_ratio = ratio;
      f.worst = i;
    }
  }
  return f;
}

/// The reasons a decay verdict gives, in the words of the monitored function (V for Kang, E for Lee).
struct DecayReasons {
  const char* below_floor;   ///< never above checks.lyapunov_floor
  const char* envelope;      ///< leaves the envelope from the peak
  const char* window_short;  ///< fewer than 3 fitted samples
  const char* grows;         ///< grows to the end of the flight (grows_to_end)
};

/// Growth to the end (docs/verdicts_decay_growth.md): the fit from the peak is too short because the
/// flight ended, not because the function fell below the floor — the fit is still open (every sample from
/// the peak to the last was above checks.lyapunov_floor) and has fewer than 3 points, so the peak is one of
/// the last 2 samples — and the last value exceeds the first by more than the hold's allowed rise,
/// last > first (1 + checks.lyapunov_rise_tolerance). `first`, `last`: the function at the first and last sample.
inline bool grows_to_end(const ChecksConfig& c, bool fit_closed, const DecayFit& fit, double first, double last) {
  return !fit_closed && !fit.valid && fit.points > 0 && last > c.lyapunov_floor &&
         last > first * (1.0 + c.lyapunov_rise_tolerance);
}

/// The decay claim (Kang's rules, README "Exponential decay"), for a flight that was not a solver failure:
/// fails at a divergence or controller failure (`stop_reason`) or outside the envelope, not judged below the
/// floor, fails when the window is too short because the function grew to the end (`grows`, grows_to_end),
/// not judged with a window too short otherwise, and is decided by the fitted rate ± the ZOH ripple bound `u`.
inline Verdict judge_decay(const ChecksConfig& c, const char* stop_reason, double peak, const DecayFit& fit, double u,
                           double envelope_log_excess, bool grows, const DecayReasons& why) {
  const double rate = fit.valid ? fit.rate : std::nan("");
  Verdict d{Outcome::NotJudged, rate, c.min_decay_rate, ""};
  if (stop_reason) {
    d.outcome = Outcome::Fails;
    d.reason = stop_reason;
  } else if (!(peak > c.lyapunov_floor)) {
    d.reason = why.below_floor;
  } else if (envelope_log_excess > std::log(c.decay_envelope_factor)) {
    d.outcome = Outcome::Fails;
    d.reason = why.envelope;
  } else if (!fit.valid && grows) {
    d.outcome = Outcome::Fails;
    d.reason = why.grows;
  } else if (!fit.valid) {
    d.reason = why.window_short;
  } else if (fit.r_squared < c.min_fit_r_squared) {
    d.outcome = Outcome::Fails;
    d.reason = "fit r^2 below checks.min_fit_r_squared";
  } else if (rate - u >= c.min_decay_rate) {
    d.outcome = Outcome::Holds;
  } else if (rate + u < c.min_decay_rate) {
    d.outcome = Outcome::Fails;
  } else {
    d.reason = "fit inconclusive: the ZOH ripple bound (decay_rate_uncertainty) straddles min_decay_rate";
  }
  return d;
}

}  // namespace quadsim::verify::detail
