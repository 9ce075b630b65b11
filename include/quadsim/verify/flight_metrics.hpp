// Controller-independent metrics of one flight, for comparing control laws (issue 16's comparison
// study): how a flight recovers, measured against the *reference* (x_r, v_r, level attitude), not
// against a controller's own shaped desired signals, so that Kang (with DT shaping), Lee and PX4 are
// judged by one yardstick.
//
// An observer of the sampled loop: observe() at every controller sample with the measured state, the
// held command and the generic diagnostics; finish() once. Holds no heap memory; observe() is a few
// comparisons and one reference evaluation.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "quadsim/control/controller_io.hpp"
#include "quadsim/control/reference.hpp"
#include "quadsim/math/quaternion.hpp"
#include "quadsim/model/state.hpp"
#include "quadsim/sim/observer.hpp"

namespace quadsim::verify {

/// When a flight counts as recovered: every error against the reference within these bounds.
struct RecoveryCriteria {
  double position = 0.1;   ///< ‖x − x_r‖ [m]
  double velocity = 0.1;   ///< ‖v − v_r‖ [m/s]
  double tilt_deg = 5.0;   ///< angle between body z and inertial z [deg]
  double body_rate = 0.1;  ///< ‖ω‖ [rad/s]
};

/// What one flight did, controller-independently. NaN where undefined.
struct FlightMetrics {
  bool recovered = false;  ///< every RecoveryCriteria bound met at the last sample (the caller also needs status ok)
  /// First sample time after which every bound holds to the end [s] (NaN if not recovered).
  double recovery_time = std::numeric_limits<double>::quiet_NaN();
  double min_ud_norm = std::numeric_limits<double>::infinity();  ///< min ‖desired thrust vector per unit mass‖ [m/s²]
  double altitude_lost = 0.0;           ///< max(0, z(0) − min z) [m]
  double peak_rotor_speed = 0.0;        ///< max commanded Ω_i [rad/s]
  /// Time with some Ω_i within 1 % of Ω_max or above [s]: the commanded speeds (ideal actuators may exceed
  /// Ω_max), with rotor lag the state's, which approach the clamp only asymptotically (hence the 1 %).
  double time_at_rotor_limit = 0.0;
  double torque_effort = 0.0;           ///< ∫ ‖τ_B‖ dt [N m s]
  double thrust_impulse = 0.0;          ///< ∫ f_t dt [N s]
  double tilt0_deg = 0.0;               ///< initial tilt [deg]
  /// The last sample's worst recovery error as a fraction of its bound (max of ‖x − x_r‖/position, …);
  /// ≤ 1 iff the last sample is within every bound. NaN before any sample.
  double final_recovery_ratio = std::numeric_limits<double>::quiet_NaN();
  // Tracking after the settling time (set_tracking; all NaN / 0 when off or no sample after it):
  long tracking_samples = 0;                                              ///< samples with t ≥ settling time
  double max_position_error = std::numeric_limits<double>::quiet_NaN();  ///< max ‖x − x_r‖ after settling [m]
  double max_velocity_error = std::numeric_limits<double>::quiet_NaN();  ///< max ‖v − v_r‖ after settling [m/s]
  double rms_position_error = std::numeric_limits<double>::quiet_NaN();  ///< RMS ‖x − x_r‖ after settling [m]
  double rms_velocity_error = std::numeric_limits<double>::quiet_NaN();  ///< RMS ‖v − v_r‖ after settling [m/s]
  /// The first held sample's collective thrust f_t as the plant receives it [N]: after the actuator (a
  /// saturated one delivers M Ω²_clipped's f_t ≥ 0; the ideal one the law's f, of either sign; with rotor
  /// lag the state's rotors'). NaN if no sample was held.
  double initial_thrust = std::numeric_limits<double>::quiet_NaN();
  /// Rotors at zero speed (Ω_i = 0: commanded Ω_i² ≤ 0, clipped at 0) in the first held sample's output,
  /// 0..4; −1 if no sample was held.
  int initial_rotors_at_zero = -1;
};

/// Accumulates FlightMetrics over the samples of one flight (an observer of the sampled loop; a new
/// one per flight).
class FlightMetricsObserver final : public sim::FlightObserver {
 public:
  /// `reference` must outlive the observer; `max_rotor_speed` Ω_max [rad/s] (0: no limit counted);
  /// `period` T [s].
  FlightMetricsObserver(const control::Reference& reference, const RecoveryCriteria& criteria, double max_rotor_speed,
                        double period)
      : reference_(&reference), criteria_(criteria), max_rotor_(max_rotor_speed), T_(period) {
    const double c = std::cos(criteria.tilt_deg * math::kPi / 180.0);
    cos_within_ = c + 1e-9;
    cos_outside_ = c - 1e-9;
  }

  /// Also measure the errors against the reference at the samples with t ≥ `settling_time` [s] (max and
  /// RMS); off (+inf) by default.
  void set_tracking(double settling_time) { settle_ = settling_time; }

  /// One controller sample at t: the measured state x (normalised q), the command held over [t, t + T]
  /// (`held` false for the final, unapplied evaluation), the diagnostics.
  void observe(double t, const model::StateVector& x, const control::ControlOutput& out,
               const control::Diagnostics& diag, bool held) {
    const double z = model::position_W(x).z();
    if (first_) {
      z0_ = z;
      m_.tilt0_deg = math::tilt_angle(model::attitude_WB(x)) * 180.0 / math::kPi;
      first_ = false;
    }
    m_.altitude_lost = std::max(m_.altitude_lost, z0_ - z);
    if (diag.has_tracking) m_.min_ud_norm = std::min(m_.min_ud_norm, diag.ud_norm);
    const control::DesiredSignals r = reference_->evaluate(t);
    const double cos_tilt = math::body_z(model::attitude_WB(x)).z();
    const double e_x = (model::position_W(x) - r.x).norm(), e_v = (model::velocity_W(x) - r.v).norm();
    const double w = model::body_rate_B(x).norm();
    inside_ = e_x <= criteria_.position && e_v <= criteria_.velocity && tilt_within(cos_tilt) &&
              w <= criteria_.body_rate;
    last_[0] = e_x, last_[1] = e_v, last_[2] = cos_tilt, last_[3] = w;
    if (t >= settle_) track(e_x, e_v);
    if (!inside_) last_outside_ = t;
    else if (std::isnan(entered_) || last_outside_ >= entered_) entered_ = t;
    if (!held) return;
    if (m_.initial_rotors_at_zero < 0) {  // the first held sample
      m_.initial_thrust = out.plant.f_t;
      m_.initial_rotors_at_zero = static_cast<int>((out.rotor_speed.array() <= 0.0).count());
    }
    const double peak = out.rotor_speed.maxCoeff();
    m_.peak_rotor_speed = std::max(m_.peak_rotor_speed, peak);
    if (max_rotor_ > 0 && peak >= 0.99 * max_rotor_) m_.time_at_rotor_limit += T_;
    m_.torque_effort += out.plant.tau_B.norm() * T_;
    m_.thrust_impulse += out.plant.f_t * T_;
  }

  void on_sample(const sim::Sample& s) override { observe(s.t, s.x, s.out, s.diag, s.applied); }

  /// The metrics; recovered iff the last sample observed is within every bound.
  FlightMetrics finish() const {
    FlightMetrics m = m_;
    m.recovered = !first_ && inside_;
    if (!first_)
      m.final_recovery_ratio = std::max({last_[0] / criteria_.position, last_[1] / criteria_.velocity,
                                         tilt_deg(last_[2]) / criteria_.tilt_deg, last_[3] / criteria_.body_rate});
    if (m.tracking_samples > 0) {
      m.rms_position_error = std::sqrt(sum_ex2_ / m.tracking_samples);
      m.rms_velocity_error = std::sqrt(sum_ev2_ / m.tracking_samples);
    }
    if (m.recovered) m.recovery_time = std::isnan(last_outside_) ? 0.0 : entered_;
    if (!std::isfinite(m.min_ud_norm)) m.min_ud_norm = std::numeric_limits<double>::quiet_NaN();
    return m;
  }

 private:
  static double tilt_deg(double cos_tilt) { return std::acos(std::clamp(cos_tilt, -1.0, 1.0)) * 180.0 / math::kPi; }
  /// tilt ≤ criteria.tilt_deg for the body z axis' vertical component cos_tilt, as tilt_deg(cos_tilt) ≤
  /// tilt_deg decides it: acos is decreasing, so away from the bound's cosine (±1e-9, far wider than acos's
  /// rounding) the comparison of cosines gives the same answer without the acos.
  bool tilt_within(double cos_tilt) const {
    if (cos_tilt >= cos_within_) return true;
    if (cos_tilt <= cos_outside_) return false;
    return tilt_deg(cos_tilt) <= criteria_.tilt_deg;
  }
  void track(double e_x, double e_v) {
    if (m_.tracking_samples++ == 0) m_.max_position_error = m_.max_velocity_error = 0.0;
    m_.max_position_error = std::max(m_.max_position_error, e_x);
    m_.max_velocity_error = std::max(m_.max_velocity_error, e_v);
    sum_ex2_ += e_x * e_x;
    sum_ev2_ += e_v * e_v;
  }

  const control::Reference* reference_;
  RecoveryCriteria criteria_;
  double max_rotor_, T_;
  FlightMetrics m_;
  bool first_ = true, inside_ = false;
  double z0_ = 0.0;
  double last_[4] = {0, 0, 1, 0};  ///< the last sample's ‖x − x_r‖, ‖v − v_r‖, cos(tilt), ‖ω‖
  double cos_within_ = 1.0, cos_outside_ = 1.0;  ///< cos(tilt bound) ± 1e-9 (tilt_within)
  double settle_ = std::numeric_limits<double>::infinity();       ///< tracking from this time [s]
  double sum_ex2_ = 0.0, sum_ev2_ = 0.0;                           ///< Σ e_x², Σ e_v² after settling
  double last_outside_ = std::numeric_limits<double>::quiet_NaN();  ///< last sample outside the bounds
  double entered_ = std::numeric_limits<double>::quiet_NaN();       ///< first sample of the current inside stretch
};

}  // namespace quadsim::verify
