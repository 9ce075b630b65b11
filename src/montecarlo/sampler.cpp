// Initial-condition sampler — see sampler.hpp for the distributions and the draw order.
#include "quadsim/montecarlo/sampler.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "quadsim/montecarlo/rng.hpp"

namespace quadsim::montecarlo {
namespace {

using math::kPi;

Quat canonical(const Quat& q) {
  const Quat n = q.normalized();
  return n.w() < 0.0 ? math::quat(-n.w(), -n.x(), -n.y(), -n.z()) : n;
}

Quat uniform_so3(RunRng& rng) {
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  const double a = std::sqrt(1.0 - u1), b = std::sqrt(u1);
  return canonical(math::quat(b * std::cos(2.0 * kPi * u3), a * std::sin(2.0 * kPi * u2),
                              a * std::cos(2.0 * kPi * u2), b * std::sin(2.0 * kPi * u3)));
}

Quat tilt_limited(RunRng& rng, double max_tilt_deg, double min_tilt_deg) {
  const double c_min = std::cos(max_tilt_deg * kPi / 180.0);
  const double c_max = min_tilt_deg > 0.0 ? std::cos(min_tilt_deg * kPi / 180.0) : 1.0;
  const double u1 = rng.uniform(), u2 = rng.uniform(), u3 = rng.uniform();
  // Clamp guards rounding only; c > −1 always since u1 < 1, so p_min is defined.
  const double c = min_tilt_deg > 0.0 ? std::clamp(c_max - u1 * (c_max - c_min), c_min, c_max)
                                      : std::clamp(1.0 - u1 * (1.0 - c_min), c_min, 1.0);
  const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
  const double phi = 2.0 * kPi * u2;
  const double psi = -kPi + 2.0 * kPi * u3;
  const Vector3d n(s * std::cos(phi), s * std::sin(phi), c);
  return canonical(math::p_min(n) * math::q_z(psi));
}

Vector3d uniform_ball(RunRng& rng, double radius, double min_radius) {
  Vector3d p;
  do {
    const double x = rng.uniform(-1.0, 1.0), y = rng.uniform(-1.0, 1.0), z = rng.uniform(-1.0, 1.0);
    p = Vector3d(x, y, z);
  } while (p.squaredNorm() > 1.0 || (min_radius > 0.0 && p.squaredNorm() == 0.0));
  if (!(min_radius > 0.0)) return radius * p;
  // The shell: r³ uniform on [r₀³, R³] from ‖p‖³ uniform on [0, 1) (header comment).
  const double n = p.norm(), r0 = min_radius * min_radius * min_radius, R = radius * radius * radius;
  return std::cbrt(r0 + n * n * n * (R - r0)) / n * p;
}

// Formats a number for an error message (full precision; only built on failure).
std::string num(double x) {
  std::ostringstream os;
  os.precision(17);
  os << x;
  return os.str();
}

}  // namespace

std::optional<std::string> validate(const SamplerParams& p) {
  switch (p.attitude) {
    case AttitudeDistribution::UniformSO3: break;
    case AttitudeDistribution::TiltLimited:
      if (!(p.max_tilt_deg > 0.0 && p.max_tilt_deg <= 180.0)) {
        return "max_tilt_deg must be in (0, 180] degrees, got " + num(p.max_tilt_deg);
      }
      if (!(p.min_tilt_deg >= 0.0 && p.min_tilt_deg <= p.max_tilt_deg)) {
        return "min_tilt_deg must be in [0, max_tilt_deg = " + num(p.max_tilt_deg) + "] degrees, got " + num(p.min_tilt_deg);
      }
      break;
    case AttitudeDistribution::Fixed: {
      const Quat& q = p.fixed_attitude;
      const double norm = std::sqrt(q.w() * q.w() + q.vec().squaredNorm());
      if (!(std::abs(norm - 1.0) <= 1e-9)) {
        return "fixed_attitude must be a unit quaternion, got norm " + num(norm);
      }
      break;
    }
    default: return std::string("attitude: unknown distribution");
  }
  for (int i = 0; i < 3; ++i) {
    const std::string axis = "[" + std::to_string(i) + "]";
    const double lo = p.position_min[i], hi = p.position_max[i];
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      return "position_min" + axis + " and position_max" + axis + " must be finite, got " + num(lo) +
             " and " + num(hi);
    }
    if (lo > hi) {
      return "position_min" + axis + " = " + num(lo) + " exceeds position_max" + axis + " = " + num(hi);
    }
    if (!std::isfinite(hi - lo)) return "position box extent along axis " + axis + " overflows";
  }
  if (!(p.velocity_radius >= 0.0 && std::isfinite(p.velocity_radius))) {
    return "velocity_radius must be finite and >= 0 m/s, got " + num(p.velocity_radius);
  }
  if (!(p.velocity_min_radius >= 0.0 && p.velocity_min_radius <= p.velocity_radius)) {
    return "velocity_min_radius must be in [0, velocity_radius = " + num(p.velocity_radius) + "] m/s, got " +
           num(p.velocity_min_radius);
  }
  if (!(p.body_rate_min_radius >= 0.0 && p.body_rate_min_radius <= p.body_rate_radius)) {
    return "body_rate_min_radius must be in [0, body_rate_radius = " + num(p.body_rate_radius) + "] rad/s, got " +
           num(p.body_rate_min_radius);
  }
  if (!(p.body_rate_radius >= 0.0 && std::isfinite(p.body_rate_radius))) {
    return "body_rate_radius must be finite and >= 0 rad/s, got " + num(p.body_rate_radius);
  }
  return std::nullopt;
}

InitialCondition sample_initial_condition(const SamplerParams& params, std::uint64_t seed,
                                          std::uint64_t run_index) {
  if (const auto err = validate(params)) throw std::invalid_argument("SamplerParams: " + *err);

  InitialCondition ic;
  RunRng att(seed, run_index, kStreamAttitude);
  switch (params.attitude) {
    case AttitudeDistribution::UniformSO3: ic.attitude_WB = uniform_so3(att); break;
    case AttitudeDistribution::TiltLimited: ic.attitude_WB = tilt_limited(att, params.max_tilt_deg, params.min_tilt_deg); break;
    case AttitudeDistribution::Fixed: ic.attitude_WB = params.fixed_attitude; break;
  }

  RunRng pos(seed, run_index, kStreamPosition);
  for (int i = 0; i < 3; ++i) {
    const double lo = params.position_min[i], hi = params.position_max[i];
    ic.position_W[i] = std::clamp(pos.uniform(lo, hi), lo, hi);
  }

  RunRng vel(seed, run_index, kStreamVelocity);
  ic.velocity_W = uniform_ball(vel, params.velocity_radius, params.velocity_min_radius);
  RunRng rate(seed, run_index, kStreamBodyRate);
  ic.body_rate_B = uniform_ball(rate, params.body_rate_radius, params.body_rate_min_radius);
  return ic;
}

}  // namespace quadsim::montecarlo
