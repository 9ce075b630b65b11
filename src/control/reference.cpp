// Reference generators — SPEC.md §8.
#include "quadsim/control/reference.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "quadsim/math/quaternion.hpp"

namespace quadsim::control {
namespace {

using Eigen::Vector3d;

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("reference: ") + what);
}

bool finite(const Vector3d& v) { return v.allFinite(); }

// Septic smoothstep and its integral, τ ∈ [0, 1] (SPEC §8). out[0] = ∫₀^τ S, out[k] = S^{(k−1)}, k = 1..4.
void smoothstep(double tau, double out[5]) {
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;
  out[0] = t4 * tau * (7.0 + tau * (-14.0 + tau * (10.0 - 2.5 * tau)));
  out[1] = t4 * (35.0 + tau * (-84.0 + tau * (70.0 - 20.0 * tau)));
  out[2] = t3 * (140.0 + tau * (-420.0 + tau * (420.0 - 140.0 * tau)));
  out[3] = t2 * (420.0 + tau * (-1680.0 + tau * (2100.0 - 840.0 * tau)));
  out[4] = tau * (840.0 + tau * (-5040.0 + tau * (8400.0 - 4200.0 * tau)));
}

}  // namespace

// --- Hover ---------------------------------------------------------------------------------------------

void HoverReference::validate() const { require(finite(position), "hover.position must be finite"); }

DesiredSignals HoverReference::evaluate(double /*t*/) const noexcept {
  DesiredSignals d;
  d.x = position;
  return d;
}

// --- Velocity steps -------------------------------------------------------------------------------------

void VelocityStepsReference::validate() const {
  require(finite(x0), "velocity_steps.x0 must be finite");
  require(!levels.empty(), "velocity_steps.levels must hold at least v_0");
  require(switch_times.size() + 1 == levels.size(),
          "velocity_steps: switch_times.size() must equal levels.size() - 1");
  for (const Vector3d& v : levels) require(finite(v), "velocity_steps.levels must be finite");
  for (std::size_t i = 0; i < switch_times.size(); ++i) {
    require(std::isfinite(switch_times[i]), "velocity_steps.switch_times must be finite");
    require(i == 0 || switch_times[i] > switch_times[i - 1],
            "velocity_steps.switch_times must be strictly increasing");
  }
  require(std::isfinite(rise_time) && rise_time >= 0.0, "velocity_steps.rise_time must be >= 0");
}

DesiredSignals VelocityStepsReference::evaluate(double t) const noexcept {
  DesiredSignals d;
  d.x = x0 + levels[0] * t;
  d.v = levels[0];
  for (std::size_t i = 0; i < switch_times.size(); ++i) {
    const double ti = switch_times[i];
    if (t <= ti) break;  // switch times increase: no later step has started either
    const Vector3d dv = levels[i + 1] - levels[i];
    if (rise_time <= 0.0 || t >= ti + rise_time) {
      // Raw step, or a smooth rise that is over: x gains Δv (t − t_i − T_r/2) since ∫₀¹ S = 1/2.
      d.x += dv * (t - ti - 0.5 * rise_time);
      d.v += dv;
    } else {
      double S[5];
      smoothstep((t - ti) / rise_time, S);
      // d/dt = (1/T_r) d/dτ: x⁽ᵏ⁺¹⁾ += Δv S⁽ᵏ⁾(τ) / T_r^k; x += Δv T_r ∫S.
      d.x += dv * (rise_time * S[0]);
      d.v += dv * S[1];
      d.a += dv * (S[2] / rise_time);
      d.j += dv * (S[3] / (rise_time * rise_time));
      d.s += dv * (S[4] / (rise_time * rise_time * rise_time));
    }
  }
  return d;
}

// --- Sine velocity --------------------------------------------------------------------------------------

void SineVelocityReference::validate() const {
  require(finite(x0) && finite(amplitude), "sine_velocity.x0 and amplitude must be finite");
  require(std::isfinite(frequency_hz) && frequency_hz > 0.0, "sine_velocity.frequency_hz must be > 0");
  require(std::isfinite(phase_rad), "sine_velocity.phase_rad must be finite");
}

DesiredSignals SineVelocityReference::evaluate(double t) const noexcept {
  const double W = 2.0 * math::kPi * frequency_hz;
  const double th = W * t + phase_rad;
  const double s = std::sin(th), c = std::cos(th);
  DesiredSignals d;
  d.x = x0 + amplitude * ((std::cos(phase_rad) - c) / W);
  d.v = amplitude * s;
  d.a = amplitude * (W * c);
  d.j = amplitude * (-W * W * s);
  d.s = amplitude * (-W * W * W * c);
  return d;
}

// --- Circle ---------------------------------------------------------------------------------------------

void CircleReference::validate() const {
  require(finite(x0), "circle.x0 must be finite");
  require(std::isfinite(radius) && radius >= 0.0, "circle.radius must be >= 0");
  require(std::isfinite(angular_rate), "circle.angular_rate must be finite");
}

DesiredSignals CircleReference::evaluate(double t) const noexcept {
  const double w = angular_rate, r = radius;
  const double c = std::cos(w * t), s = std::sin(w * t);
  const double rw = r * w, rw2 = rw * w, rw3 = rw2 * w, rw4 = rw3 * w;
  DesiredSignals d;
  d.x = x0 + Vector3d(r * (c - 1.0), r * s, 0.0);
  d.v = Vector3d(-rw * s, rw * c, 0.0);
  d.a = Vector3d(-rw2 * c, -rw2 * s, 0.0);
  d.j = Vector3d(rw3 * s, -rw3 * c, 0.0);
  d.s = Vector3d(rw4 * c, rw4 * s, 0.0);
  return d;
}

// --- Heading and the combined reference -----------------------------------------------------------------

void HeadingReference::validate() const {
  require(std::isfinite(psi0) && std::isfinite(rate), "heading.psi0 and heading.rate must be finite");
}

Reference::Reference(PositionReference position, HeadingReference heading)
    : position_(std::move(position)), heading_(heading) {
  std::visit([](const auto& p) { p.validate(); }, position_);
  heading_.validate();
}

DesiredSignals Reference::evaluate(double t) const noexcept {
  DesiredSignals d = std::visit([t](const auto& p) { return p.evaluate(t); }, position_);
  d.psi = heading_.psi0 + heading_.rate * t;
  d.psi_dot = heading_.rate;
  d.psi_ddot = 0.0;
  return d;
}

}  // namespace quadsim::control
