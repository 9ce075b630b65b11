// quadsim command line: parse, call the library, map errors to exit codes.
//   0 success; 1 runtime/output error; 2 usage or configuration error; 3 a flight ended not ok.
#include <CLI/CLI.hpp>
#include <iostream>
#include <memory>

#include "quadsim/io/config.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/summary.hpp"

namespace {

constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;
constexpr int kExitFlightNotOk = 3;

/// Loads a config; a ConfigError gets the file name in front ("config.json: vehicle.mass: ...").
quadsim::io::Config load(const std::string& path) {
  try {
    return quadsim::io::load_config(path);
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(path);
  }
}

int cmd_run(const std::string& config_path, const std::string& out_dir) {
  using namespace quadsim;
  const io::Config config = load(config_path);
  for (const auto& n : config.notes) std::cerr << config_path << ": note: " << n << '\n';
  io::ensure_output_directory(out_dir);
  auto model = std::make_shared<const sim::FlightModel>(config);
  sim::Simulator simulator(model);
  sim::TrajectoryLog log;
  const sim::FlightResult r = simulator.fly(config.initial_state, &log);
  const nlohmann::json summary = sim::flight_summary(r, *model);
  io::write_file_atomic(out_dir + "/trajectory.csv", [&](std::ostream& os) { log.write_csv(os); });
  io::write_json_atomic(out_dir + "/summary.json", summary);
  std::cout << "status: " << summary["status"].get<std::string>();
  if (!r.message.empty()) std::cout << " (" << r.message << ")";
  std::cout << "\nwrote " << out_dir << "/summary.json and " << out_dir << "/trajectory.csv (" << log.rows().size()
            << " rows)\n";
  return r.status == sim::FlightStatus::Ok ? 0 : kExitFlightNotOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim: batch simulator for the quaternion quadrotor controller of Kang, Sadegh & Urschel.\n"
               "Exit codes: 0 ok, 1 runtime or output error, 2 usage or configuration error, 3 a flight ended\n"
               "with a status other than ok (its summary is still written)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("quadsim ") + QUADSIM_VERSION);

  std::string run_config, run_out = "out";
  CLI::App* run = app.add_subcommand("run", "Fly one configuration; write DIR/summary.json and DIR/trajectory.csv.");
  run->add_option("config", run_config, "Configuration file (JSON; see README 'Configuration')")->required();
  run->add_option("-o,--output", run_out, "Output directory (created if missing)")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }

  try {
    if (*run) return cmd_run(run_config, run_out);
  } catch (const quadsim::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}
