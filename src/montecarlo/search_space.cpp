// The study's initial-state space as a unit box — see search_space.hpp for the map and why it preserves
// the study's distribution.
#include "quadsim/montecarlo/search_space.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace quadsim::montecarlo {
namespace {

using math::kPi;

// The largest double below 1: the sampler's uniforms never reach 1.
constexpr double kBelowOne = 1.0 - 0x1.0p-53;

Quat canonical(const Quat& q) {  // as the sampler: normalised, w ≥ 0
  const Quat n = q.normalized();
  return n.w() < 0.0 ? math::quat(-n.w(), -n.x(), -n.y(), -n.z()) : n;
}

// Uniform in the ball of radius R from (radius, polar, azimuth) coordinates (header comment).
// With a shell (r0 > 0): r³ uniform on [r0³, R³], as the sampler.
Vector3d ball(double R, double r0, const double* u) {
  const double r = r0 > 0.0 ? std::cbrt(r0 * r0 * r0 + u[0] * (R * R * R - r0 * r0 * r0)) : R * std::cbrt(u[0]);
  const double z = 1.0 - 2.0 * u[1];
  const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double phi = 2.0 * kPi * u[2];
  return r * Vector3d(s * std::cos(phi), s * std::sin(phi), z);
}

}  // namespace

SearchSpace::SearchSpace(const SamplerParams& params) : params_(params) {
  if (const auto err = validate(params)) throw std::invalid_argument("SamplerParams: " + *err);
  attitude_dims_ = params.attitude == AttitudeDistribution::Fixed ? 0 : 3;
  dim_ = attitude_dims_;
  for (int i = 0; i < 3; ++i)
    if (params.position_min[i] < params.position_max[i]) position_axes_[i] = dim_++;
  if (params.velocity_radius > 0.0) {
    velocity_at_ = dim_;
    dim_ += 3;
  }
  if (params.body_rate_radius > 0.0) {
    body_rate_at_ = dim_;
    dim_ += 3;
  }
}

InitialCondition SearchSpace::at(const double* u_in) const {
  double u[12];  // at most 3 + 3 + 3 + 3 coordinates
  for (int i = 0; i < dim_; ++i) {
    if (std::isnan(u_in[i]))
      throw std::invalid_argument("SearchSpace::at: coordinate " + std::to_string(i) + " is NaN");
    u[i] = std::clamp(u_in[i], 0.0, 1.0);
  }
  InitialCondition ic;
  const SamplerParams& p = params_;
  switch (p.attitude) {
    case AttitudeDistribution::UniformSO3: {  // Shoemake, exactly the sampler's formula
      const double a = std::sqrt(1.0 - u[0]), b = std::sqrt(u[0]);
      ic.attitude_WB = canonical(math::quat(b * std::cos(2.0 * kPi * u[2]), a * std::sin(2.0 * kPi * u[1]),
                                            a * std::cos(2.0 * kPi * u[1]), b * std::sin(2.0 * kPi * u[2])));
      break;
    }
    case AttitudeDistribution::TiltLimited: {  // the sampler's formula; u1 < 1 keeps n_z > −1
      const double c_min = std::cos(p.max_tilt_deg * kPi / 180.0);
      const double c_max = p.min_tilt_deg > 0.0 ? std::cos(p.min_tilt_deg * kPi / 180.0) : 1.0;
      const double u0 = std::min(u[0], kBelowOne);
      const double c = p.min_tilt_deg > 0.0 ? std::clamp(c_max - u0 * (c_max - c_min), c_min, c_max)
                                            : std::clamp(1.0 - u0 * (1.0 - c_min), c_min, 1.0);
      const double s = std::sqrt(std::max(0.0, 1.0 - c * c));
      const double phi = 2.0 * kPi * u[1];
      const double psi = -kPi + 2.0 * kPi * u[2];
      ic.attitude_WB = canonical(math::p_min(Vector3d(s * std::cos(phi), s * std::sin(phi), c)) * math::q_z(psi));
      break;
    }
    case AttitudeDistribution::Fixed: ic.attitude_WB = p.fixed_attitude; break;
  }
  for (int i = 0; i < 3; ++i) {
    const double lo = p.position_min[i], hi = p.position_max[i];
    ic.position_W[i] = position_axes_[i] < 0 ? lo : std::clamp(lo + (hi - lo) * u[position_axes_[i]], lo, hi);
  }
  if (velocity_at_ >= 0) ic.velocity_W = ball(p.velocity_radius, p.velocity_min_radius, u + velocity_at_);
  if (body_rate_at_ >= 0) ic.body_rate_B = ball(p.body_rate_radius, p.body_rate_min_radius, u + body_rate_at_);
  return ic;
}

std::vector<std::string> SearchSpace::coordinate_names() const {
  std::vector<std::string> n;
  if (params_.attitude == AttitudeDistribution::UniformSO3) n = {"attitude_u1", "attitude_u2", "attitude_u3"};
  if (params_.attitude == AttitudeDistribution::TiltLimited) n = {"tilt_cap_u", "tilt_azimuth_u", "heading_u"};
  const char* axes[3] = {"position_x_u", "position_y_u", "position_z_u"};
  for (int i = 0; i < 3; ++i)
    if (position_axes_[i] >= 0) n.push_back(axes[i]);
  for (const char* ball_name : {"velocity", "body_rate"}) {
    if ((ball_name[0] == 'v' ? velocity_at_ : body_rate_at_) < 0) continue;
    for (const char* part : {"_radius_u", "_polar_u", "_azimuth_u"}) n.push_back(std::string(ball_name) + part);
  }
  return n;
}

}  // namespace quadsim::montecarlo
