#include "quadsim/io/montecarlo_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/verify/checked_flight.hpp"

namespace quadsim::io {

using nlohmann::json;

const char* default_config_text() {
  // Keep identical to configs/montecarlo_default.json (a test checks it).
  return R"({
  "description": "Default Monte-Carlo study of Theorem 2: the paper's simulation vehicle (Table I) and gains (Table IV), velocity mode, hover at the origin, DT shaping on, 10 s flights at 400 Hz on CVODE (Adams, rtol 1e-9 and atol 2e-9 as the general default; early-step growth limit 4 and convergence coefficient 0.2, see docs/performance.md). Attitudes uniform on SO(3), positions in a 2 m box, velocities in a 1 m/s ball, body rates in a 0.5 rad/s ball.",
  "vehicle": {"mass": 1.5, "inertia": [0.0181, 0.0181, 0.0362], "gravity": 9.806, "arm_length": 0.225,
              "thrust_coefficient": 1.031e-5, "torque_coefficient": 1.973e-6, "rotor_inertia": 0.0,
              "max_rotor_speed": 1250.0},
  "simulation": {"duration": 10.0, "output_rate_hz": 100,
                 "integrator": {"type": "cvode", "method": "adams", "rtol": 1e-9, "atol": 2e-9,
                                "eta_max_early_step": 4, "nonlinear_conv_coef": 0.2}},
  "controller": {"type": "kang", "rate_hz": 400, "attitude_mode": "transport",
                 "K_v": [2.5, 2.5, 2.5], "K_x": [4, 4, 4], "K_i": [0, 0, 0], "k_q": 1.9684,
                 "K_omega": [0.2263, 0.2263, 0.2263], "lambda_q": 0.125, "lambda_u": 0.3426, "k_psi": 2.0,
                 "actuator": "ideal"},
  "reference": {"type": "hover", "position": [0, 0, 0], "dt_shaping": {"enabled": true, "a": 2.0, "rate_matched": false}},
  "montecarlo": {"n": 1000, "seed": 1,
                 "attitude": {"distribution": "uniform"},
                 "position_min": [-1, -1, -1], "position_max": [1, 1, 1],
                 "velocity_radius": 1.0, "body_rate_radius": 0.5, "worst_runs": 5}
}
)";
}

montecarlo::MonteCarloConfig parse_montecarlo(const json& document, const sim::DivergenceLimits& limits) {
  montecarlo::MonteCarloConfig mc;  // the default study's sampling (README): a missing key or section means it
  if (!document.is_object() || !document.contains("montecarlo")) return mc;
  const JsonObject o(document["montecarlo"], "montecarlo");
  mc.n = static_cast<std::uint64_t>(o.integer("n", static_cast<long>(mc.n), 1, 100'000'000));
  mc.seed = static_cast<std::uint64_t>(o.integer("seed", static_cast<long>(mc.seed), 0, (1L << 62)));
  mc.worst_runs = static_cast<int>(o.integer("worst_runs", mc.worst_runs, 0, 1000));
  if (auto a = o.optional_object("attitude")) {
    const std::string d = a->choice("distribution", {"uniform", "tilt_limited", "fixed"}, std::string("uniform"));
    mc.sampler.attitude = d == "uniform"        ? montecarlo::AttitudeDistribution::UniformSO3
                          : d == "tilt_limited" ? montecarlo::AttitudeDistribution::TiltLimited
                                                : montecarlo::AttitudeDistribution::Fixed;
    if (d == "tilt_limited") {
      mc.sampler.max_tilt_deg = a->number("max_tilt_deg", 180.0);
      mc.sampler.min_tilt_deg = a->number("min_tilt_deg", 0.0);
    } else {
      for (const char* k : {"max_tilt_deg", "min_tilt_deg"})
        if (a->has(k)) a->fail(k, "applies only to \"distribution\": \"tilt_limited\" (got \"" + d + "\")");
    }
    if (d == "fixed") {
      const Eigen::VectorXd q = a->vector("quaternion", 4);
      if (!(q.norm() > 1e-9)) a->fail("quaternion", "must be a unit quaternion [w,x,y,z] (got a zero quaternion)");
      const Eigen::VectorXd u = q / q.norm();
      mc.sampler.fixed_attitude = math::quat(u[0], u[1], u[2], u[3]);
    } else {
      a->accept("quaternion");
    }
    a->finish();
  }
  mc.sampler.position_min = o.vec3("position_min", mc.sampler.position_min);
  mc.sampler.position_max = o.vec3("position_max", mc.sampler.position_max);
  mc.sampler.velocity_radius = o.nonnegative("velocity_radius", mc.sampler.velocity_radius);
  mc.sampler.body_rate_radius = o.nonnegative("body_rate_radius", mc.sampler.body_rate_radius);
  mc.sampler.velocity_min_radius = o.nonnegative("velocity_min_radius", 0.0);
  mc.sampler.body_rate_min_radius = o.nonnegative("body_rate_min_radius", 0.0);
  o.finish();
  if (auto err = validate(mc.sampler)) throw ConfigError("montecarlo", *err);
  // Every sampled start must be inside simulation.divergence: a run that starts diverged says nothing.
  const montecarlo::SamplerParams& sp = mc.sampler;
  const double far_corner = sp.position_min.cwiseAbs().cwiseMax(sp.position_max.cwiseAbs()).norm();
  auto outside = [](const std::string& what, double v, const char* limit, double lim) {
    return what + " = " + format_number(v) + " reaches outside simulation.divergence." + limit + " = " +
           format_number(lim);
  };
  if (far_corner > limits.max_position)
    throw ConfigError("montecarlo.position_max", outside("the box's farthest corner |x|", far_corner, "max_position", limits.max_position));
  if (sp.velocity_radius > limits.max_velocity)
    throw ConfigError("montecarlo.velocity_radius", outside("velocity_radius", sp.velocity_radius, "max_velocity", limits.max_velocity));
  if (sp.body_rate_radius > limits.max_body_rate)
    throw ConfigError("montecarlo.body_rate_radius", outside("body_rate_radius", sp.body_rate_radius, "max_body_rate", limits.max_body_rate));
  return mc;
}

json merge_reports(const std::vector<json>& shards) {
  montecarlo::check_mergeable(shards);
  const json& resolved = shards.front().at("config");
  const Config cfg = parse_config(resolved, "merged report");
  const montecarlo::MonteCarloConfig mc = parse_montecarlo(resolved, cfg.simulation.divergence);
  const verify::CheckedModel model(cfg, cfg.checks);
  return montecarlo::merge_checked_reports(shards, model, mc);
}

void take_exact_seed(const nlohmann::json& doc, montecarlo::MonteCarloConfig& mc) {
  if (!doc.is_object() || !doc.contains("montecarlo") || !doc["montecarlo"].is_object()) return;
  const nlohmann::json& m = doc["montecarlo"];
  if (!m.contains("seed")) return;
  const nlohmann::json& s = m["seed"];
  if (s.is_number_unsigned() || (s.is_number_integer() && s.get<std::int64_t>() >= 0)) {
    const std::uint64_t seed = s.get<std::uint64_t>();
    if (seed > kMaxSeed)
      throw ConfigError("montecarlo.seed", "must be in [0, " + std::to_string(kMaxSeed) + "] (got " +
                                                            std::to_string(seed) + ")");
    mc.seed = seed;
  }
}

std::string fit_output_rate(nlohmann::json& doc) {
  if (!doc.is_object()) return "";
  const Config defaults;
  auto number = [](const nlohmann::json& d, const char* section, const char* key, double fallback) {
    if (!d.contains(section) || !d[section].is_object() || !d[section].contains(key)) return fallback;
    const nlohmann::json& v = d[section][key];
    return v.is_number() ? v.get<double>() : std::nan("");
  };
  const double rate = number(doc, "controller", "rate_hz", defaults.controller.rate_hz);
  const double out = number(doc, "simulation", "output_rate_hz", defaults.simulation.output_rate_hz);
  if (!(rate > 0) || !(out > 0) || !std::isfinite(rate) || !std::isfinite(out)) return "";  // refused, naming the key
  const double per = rate / out;
  if (per >= 1.0 - 1e-9 && std::abs(per - std::round(per)) <= 1e-9 * std::max(1.0, per)) return "";
  if (doc.contains("simulation") && !doc["simulation"].is_object()) return "";
  doc["simulation"]["output_rate_hz"] = rate;
  char buf[256];
  std::snprintf(buf, sizeof buf, "simulation.output_rate_hz %g Hz does not divide controller.rate_hz %g Hz; no trajectory "
                "is written here, so it is set to %g Hz (recorded in the resolved config)", out, rate, rate);
  return buf;
}

StudyDocument parse_study(json doc, const std::string& source) {
  StudyDocument s;
  if (const std::string fit = fit_output_rate(doc); !fit.empty()) s.notes.push_back(fit);
  try {
    s.config = parse_config(doc, source);
    s.mc = parse_montecarlo(doc, s.config.simulation.divergence);
    take_exact_seed(doc, s.mc);
  } catch (const ConfigError& e) {
    throw e.with_source(source);
  }
  s.resolved = to_json(s.config);
  s.resolved.erase("initial_state");
  s.resolved["montecarlo"] = montecarlo::to_json(s.mc);
  if (doc.is_object() && doc.contains("initial_state"))
    s.notes.push_back("initial_state of the config is ignored and not recorded: a study samples its own initial "
                      "states (montecarlo.*)");
  return s;
}

}  // namespace quadsim::io
