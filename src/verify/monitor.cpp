// SPEC §4 "Monitor": V (34), minima of ‖u_d‖ and q̃0, rises of V, decay fit, verdicts.
#include "quadsim/verify/monitor.hpp"

#include "quadsim/io/json_util.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadsim::verify {

using nlohmann::json;

namespace {
json verdict_json(const Verdict& v) { return {{"holds", v.holds}, {"value", io::finite_or_null(v.value)}, {"threshold", io::finite_or_null(v.threshold)}}; }
}  // namespace

bool MonitorResult::all_claims_hold() const {
  return ud_bounded_away_from_zero.holds && qtilde0_bounded_away_from_zero.holds && exponential_decay.holds &&
         lyapunov_nonincreasing.holds && converged.holds;
}

const Verdict& verdict(const MonitorResult& r, int i) {
  switch (i) {
    case 0: return r.ud_bounded_away_from_zero;
    case 1: return r.qtilde0_bounded_away_from_zero;
    case 2: return r.exponential_decay;
    case 3: return r.lyapunov_nonincreasing;
    default: return r.converged;
  }
}

double lyapunov_value(const MonitorSetup& s, const control::Diagnostics& d) {
  const Eigen::Vector3d& w = d.w_tilde_r_B;
  // eᵀ P e over the first e_dim entries (the rest of e and of the padded P are zero). Fixed-size lazy
  // products: Eigen would send the 9×9 product to its generic gemv (4× the instructions).
  double e_term;
  if (d.e_dim == 6) {
    const auto e6 = d.e.head<6>();
    e_term = e6.dot(s.P.topLeftCorner<6, 6>().lazyProduct(e6));
  } else {
    e_term = d.e.dot(s.P.lazyProduct(d.e));
  }
  return 0.5 * w.dot(s.inertia.cwiseProduct(w)) + 2.0 * s.k_q * (1.0 - d.q_tilde.w()) + e_term;
}

FlightMonitor::FlightMonitor(const MonitorSetup& setup)
    : setup_(&setup), attitude_bound_(setup.checks.converged_attitude_deg * math::kPi / 180.0),
      fit_(setup.checks.lyapunov_floor) {}

double FlightMonitor::observe(double t, const control::Diagnostics& d) {
  const Eigen::Vector3d& a_d = d.a_d_W;
  const ChecksConfig& c = setup_->checks;
  const double V = lyapunov_value(*setup_, d);
  if (r_.samples == 0) {
    r_.V0 = V;
    r_.omega_tilde0 = d.w_tilde_B.norm();
  }
  ++r_.samples;
  r_.V_final = V;
  if (d.ud_norm < r_.min_ud_norm) {
    r_.min_ud_norm = d.ud_norm;
    r_.t_min_ud_norm = t;
  }
  if (d.q_tilde.w() < r_.min_qtilde0) {
    r_.min_qtilde0 = d.q_tilde.w();
    r_.t_min_qtilde0 = t;
  }
  // min ‖ẍ_d + g e_z‖ tracked squared (the root is taken in finish()).
  ud_min_dt_path_sq_ = std::min(ud_min_dt_path_sq_, Eigen::Vector3d(a_d.x(), a_d.y(), a_d.z() + setup_->gravity).squaredNorm());
  if (d.sign_flipped) ++r_.flips;
  // A flip changes q̃ → −q̃ and so ω̃_r: V jumps there (D7); judge monotonicity between flips only.
  if (have_prev_ && !d.sign_flipped && V_prev_ > c.lyapunov_floor && V > V_prev_) {
    ++r_.increases;
    const double rel = (V - V_prev_) / V_prev_;
    if (rel > r_.max_relative_increase) {
      r_.max_relative_increase = rel;
      r_.t_max_relative_increase = t;
    }
  }
  // The decay fit runs from the last maximum of V: a DT start has V(0) ≈ 0 and the zero-order hold
  // lifts V by O(T²) first (measured: 10× the rate ⇒ 100× smaller peak), so the exponential phase
  // starts at the peak.
  // One logarithm per sample serves both envelopes (in log form, no exp in the loop) and the fit.
  const double log_V = V > 0.0 ? std::log(V) : -std::numeric_limits<double>::infinity();
  if (V > V_peak_) {
    V_peak_ = V;
    log_V_peak_ = log_V;
    t_peak_ = t;
    fit_ = LogLinearFit(c.lyapunov_floor);
    r_.envelope_log_excess = 0.0;
  }
  fit_.add(t, V, log_V);
  if (!fit_.closed() && V > c.lyapunov_floor && V_peak_ > 0)
    r_.envelope_log_excess = std::max(r_.envelope_log_excess, log_V - log_V_peak_ + c.min_decay_rate * (t - t_peak_));
  if (setup_->certificate.gamma > 0 && r_.V0 > 0) {
    // max_t V(t) / (V0 e^{−γ t}) = exp(max_t [ln V(t) + γ t] − ln V0)
    if (!r_.envelope_checked) log_V0_ = std::log(r_.V0);
    r_.envelope_checked = true;
    const double log_ratio = log_V + setup_->certificate.gamma * t - log_V0_;
    if (log_ratio > max_log_ratio_) {  // rare once V decays: the exp stays out of the common path
      max_log_ratio_ = log_ratio;
      r_.envelope_worst_ratio = std::exp(log_ratio);
    }
  }
  const double pos_sq = d.e.segment<3>(d.e_dim == 9 ? 3 : 0).squaredNorm();
  const double vel_sq = d.e.segment<3>(d.e_dim == 9 ? 6 : 3).squaredNorm();
  if (pos_sq > c.converged_position * c.converged_position || vel_sq > c.converged_velocity * c.converged_velocity ||
      !attitude_bound_.holds(d.attitude_error) ||
      !(d.rate_error <= c.converged_body_rate))
    r_.convergence_time = t;
  else if (!std::isfinite(r_.convergence_time) && r_.samples == 1)
    r_.convergence_time = 0.0;
  V_prev_ = V;
  have_prev_ = true;
  return V;
}

MonitorResult FlightMonitor::finish(bool ok, double pos_err, double vel_err, double att_err, double rate_err) {
  const ChecksConfig& c = setup_->checks;
  const Certificate& cert = setup_->certificate;
  MonitorResult& r = r_;
  r.fit = fit_.result();
  r.ud_min_dt_path = std::sqrt(ud_min_dt_path_sq_);

  r.ud_bounded_away_from_zero = {ok && r.min_ud_norm >= c.min_ud_norm, r.min_ud_norm, c.min_ud_norm};
  r.qtilde0_bounded_away_from_zero = {ok && r.min_qtilde0 >= c.min_qtilde0, r.min_qtilde0, c.min_qtilde0};
  // V at or below the floor from the first sample (rate-matched DT: V(0) = 0) leaves nothing to decay.
  const bool trivially_small = V_peak_ <= c.lyapunov_floor;
  // Exponential decay: from its peak V stays under C e^{−γ_min t} (the theorem's form, C for the
  // rounded top and the several modes of V) and the least-squares rate is at least γ_min. r² is reported:
  // V mixes a fast attitude and a slow translation mode, so ln V is not one straight line (r² ≈ 0.8).
  const bool envelope = r.envelope_log_excess <= std::log(c.decay_envelope_factor);
  const bool fit_good = r.fit.valid && r.fit.r_squared >= c.min_fit_r_squared && envelope;
  r.exponential_decay = {ok && (trivially_small || (fit_good && r.fit.rate >= c.min_decay_rate)),
                         r.fit.valid ? r.fit.rate : std::nan(""), c.min_decay_rate};
  r.lyapunov_nonincreasing = {ok && r.max_relative_increase <= c.lyapunov_rise_tolerance, r.max_relative_increase,
                              c.lyapunov_rise_tolerance};
  const bool conv = ok && pos_err <= c.converged_position && vel_err <= c.converged_velocity &&
                    att_err <= c.converged_attitude_deg && rate_err <= c.converged_body_rate;
  r.converged = {conv, pos_err, c.converged_position};
  if (!conv) r.convergence_time = std::nan("");

  r.assume_dt = setup_->dt_shaping;
  r.assume_gain = cert.gain_condition;
  r.assume_law = setup_->theory_law;
  r.assume_actuator = setup_->ideal_actuator;
  r.omega_tilde0_bound = 0.0;
  if (cert.gain_condition && std::isfinite(r.ud_min_dt_path) && r.ud_min_dt_path > c.min_ud_norm)
    r.omega_tilde0_bound = omega_tilde_bound(cert, r.ud_min_dt_path, c.min_ud_norm, std::clamp(c.min_qtilde0, 0.0, 1.0));
  r.assume_omega = r.omega_tilde0 <= r.omega_tilde0_bound;
  r.assume_smooth = setup_->smooth_reference;
  r.assumptions_hold =
      r.assume_dt && r.assume_gain && r.assume_omega && r.assume_law && r.assume_actuator && r.assume_smooth;
  return r;
}

void add_to_summary(const MonitorSetup& setup, const MonitorResult& r, json& j) {
  j["min_ud_norm"] = io::finite_or_null(r.min_ud_norm);
  j["min_qtilde0"] = io::finite_or_null(r.min_qtilde0);
  j["lyapunov"] = {{"V0", r.V0},
                   {"V_final", r.V_final},
                   {"decay_rate", r.fit.valid ? json(r.fit.rate) : json(nullptr)},
                   {"intercept", r.fit.valid ? json(r.fit.intercept) : json(nullptr)},
                   {"r_squared", r.fit.valid ? json(r.fit.r_squared) : json(nullptr)},
                   {"fit_points", r.fit.points},
                   {"decay_envelope_log_excess", r.envelope_log_excess},
                   {"fit_t_start", r.fit.t_start},
                   {"fit_t_end", r.fit.t_end},
                   {"floor", setup.checks.lyapunov_floor},
                   {"increases", r.increases},
                   {"max_relative_increase", r.max_relative_increase},
                   {"t_max_relative_increase", r.t_max_relative_increase},
                   {"sign_flips", r.flips},
                   {"guaranteed_rate", setup.certificate.gamma},
                   {"envelope_checked", r.envelope_checked},
                   {"envelope_worst_ratio", r.envelope_checked ? json(r.envelope_worst_ratio) : json(nullptr)},
                   {"envelope_holds", r.envelope_checked
                                          ? json(r.envelope_worst_ratio <= 1.0 + setup.checks.envelope_tolerance)
                                          : json(nullptr)}};
  j["t_min_ud_norm"] = r.t_min_ud_norm;
  j["t_min_qtilde0"] = r.t_min_qtilde0;
  j["convergence_time"] = io::finite_or_null(r.convergence_time);
  json claims;
  for (int i = 0; i < 5; ++i) claims[kClaimNames[i]] = verdict_json(verdict(r, i));
  claims["theorem2_assumptions"] = {{"holds", r.assumptions_hold},
                                    {"dt_shaping", r.assume_dt},
                                    {"gain_condition", r.assume_gain},
                                    {"theory_attitude_mode", r.assume_law},
                                    {"ideal_actuator", r.assume_actuator},
                                    {"smooth_reference", r.assume_smooth},
                                    {"omega_tilde0_within_bound", r.assume_omega},
                                    {"value", r.omega_tilde0},
                                    {"threshold", r.omega_tilde0_bound},
                                    {"ud_min_desired_path", io::finite_or_null(r.ud_min_dt_path)}};
  claims["all_hold"] = r.all_claims_hold();
  // The claims of Theorem 2's statement; V's monotonicity belongs to the continuous-time proof.
  claims["theorem2_claims_hold"] = r.ud_bounded_away_from_zero.holds && r.qtilde0_bounded_away_from_zero.holds &&
                                   r.exponential_decay.holds && r.converged.holds;
  j["claims"] = claims;
}

}  // namespace quadsim::verify
