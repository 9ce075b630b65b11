// `quadsim certify`: the Lyapunov certificate of a configuration (verify/certificate.hpp).
#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/model/vehicle_limits.hpp"

namespace quadsim::cli {
namespace {

int cmd_certify(const std::string& config_path, const std::string& out) {
  const io::Config config = load(config_path);
  if (config.controller.type != io::ControllerConfig::Type::Kang)
    throw io::ConfigError("controller.type", std::string("certify needs the \"kang\" controller (got \"") +
                                                 io::to_string(config.controller.type) + "\")")
        .with_source(config_path);
  if (!out.empty()) {
    check_report_path(out);
    probe_writable(out);
  }
  const auto model_ptr = make_model(config, config_path);
  const verify::Certificate& c = model_ptr->monitor_setup()->certificate;
  nlohmann::json j = verify::to_json(c);
  j["schema"] = "quadsim.certificate/1";
  j["config"] = config_path;
  // The vehicle against its rotors (model/vehicle_limits.hpp); thrust_to_weight null without max_rotor_speed.
  const model::VehicleParams& v = config.vehicle;
  j["hover_rotor_speed"] = v.hover_rotor_speed();
  j["max_rotor_speed"] = v.max_rotor_speed > 0 ? nlohmann::json(v.max_rotor_speed) : nlohmann::json(nullptr);
  j["thrust_to_weight"] = v.max_rotor_speed > 0 ? nlohmann::json(model::thrust_to_weight(v)) : nlohmann::json(nullptr);
  if (out.empty()) std::cout << j.dump(2) << '\n';
  else io::write_json_atomic(out, j);
  std::fprintf(stderr,
               "certify %s: %s mode, residual %.1e, c = %.4f, 4c^2 = %.4f, eta*lambda_u*k_q = %.4f -> gain condition %s "
               "(ratio %.3f, lambda_u_min %.4f); gamma = %.4g 1/s\n",
               config_path.c_str(), c.dyn.position_mode ? "position" : "velocity", c.residual, c.c, c.four_c_sq,
               c.gain_lhs, c.gain_condition ? "HOLDS" : "FAILS", c.gain_ratio, c.lambda_u_min, c.gamma);
  // What depends on the vehicle (its inertia and rotors), so that two vehicles' summaries differ where they do.
  char tw[32] = "-", bounds[160] = "none (the gain condition fails)";
  if (v.max_rotor_speed > 0) std::snprintf(tw, sizeof tw, "%.3g", model::thrust_to_weight(v));
  if (c.gain_condition)
    std::snprintf(bounds, sizeof bounds, "%.4g rad/s to keep q~0 >= 0, %.4g rad/s to keep |u_d| > 0 at u = g",
                  c.omega_tilde_bound_qtilde0, c.omega_tilde_bound_ud_at_g);
  std::fprintf(stderr,
               "  vehicle: hover %.0f rad/s, thrust/weight %s; attitude rate 2 lmin(K_w)/lmax(I_f) = %.4g 1/s; "
               "certified |w~(0)| (DT start): %s\n",
               v.hover_rotor_speed(), tw, c.attitude_rate, bounds);
  return c.gain_condition ? kExitOk : kExitNotOk;
}

}  // namespace

Command add_certify(CLI::App& app) {
  auto config = std::make_shared<std::string>(), out = std::make_shared<std::string>();
  CLI::App* cert = app.add_subcommand("certify", "Lyapunov certificate of a configuration: P of (35), c = |PB|, Theorem 2's\n"
                                                 "gain condition, Theorem 1/2 rates, the |w~(0)| bound. Exit 0 if the gain\n"
                                                 "condition holds, 3 if not.\n"
                                                 "Example: quadsim certify configs/tilt30_recovery.json");
  cert->add_option("config", *config, "Configuration file with controller.type \"kang\"")->required();
  cert->add_option("-o,--output", *out, "Write the certificate JSON here (default, or -: stdout; the one-line\n"
                                          "summary is on stderr either way; docs/outputs_paths.md)");
  add_set_option(*cert);
  return {cert, [config, out] { return cmd_certify(*config, *out); }};
}

}  // namespace quadsim::cli
