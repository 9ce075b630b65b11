// quadsim command line: parse, call the library, map errors to exit codes.
//   0 success; 1 runtime/output error; 2 usage or configuration error; 3 a flight ended not ok.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <memory>

#include "quadsim/io/config.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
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

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

nlohmann::json read_json_file(const std::string& path) {
  try {
    return quadsim::io::parse_json_text(quadsim::io::read_text_file(path));
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(path);
  }
}

int cmd_run(const std::string& config_path, const std::string& out_dir, const std::string& replay, long index) {
  using namespace quadsim;
  io::Config config;
  if (!replay.empty()) {
    // Replays run `index` of a Monte-Carlo report alone: its resolved config and its sampled start.
    const nlohmann::json rep = read_json_file(replay);
    const std::string schema = rep.value("schema", "");
    if (schema != "quadsim.montecarlo/2" && schema != "quadsim.montecarlo/1")  // /1: only its config is read
      throw io::ConfigError("", replay + ": not a quadsim.montecarlo/2 report");
    config = io::parse_config(rep.at("config"), replay);
    const montecarlo::MonteCarloConfig mc =
        montecarlo::parse_montecarlo(rep.at("config"), io::parse_config(rep.at("config"), replay).simulation.divergence);
    if (index < 0 || static_cast<std::uint64_t>(index) >= mc.n)
      throw io::ConfigError("--index", "must be in [0, " + std::to_string(mc.n) + ") (got " + std::to_string(index) + ")");
    config.initial_state = montecarlo::initial_state_of(mc, static_cast<std::uint64_t>(index));
  } else {
    if (config_path.empty()) throw io::ConfigError("", "give a config file or --replay REPORT --index I");
    config = load(config_path);
  }
  for (const auto& n : config.notes) std::cerr << config.source << ": note: " << n << '\n';
  io::ensure_output_directory(out_dir);
  auto model = std::make_shared<const sim::FlightModel>(config);
  sim::Simulator simulator(model);
  sim::TrajectoryLog log;
  const sim::FlightResult r = simulator.fly(config.initial_state, &log);
  nlohmann::json summary = sim::flight_summary(r, *model);
  if (!replay.empty()) summary["replay"] = {{"report", replay}, {"index", index}};
  io::write_file_atomic(out_dir + "/trajectory.csv", [&](std::ostream& os) { log.write_csv(os); });
  io::write_json_atomic(out_dir + "/summary.json", summary);
  std::cout << "status: " << summary["status"].get<std::string>();
  if (!r.message.empty()) std::cout << " (" << r.message << ")";
  std::cout << "\nwrote " << out_dir << "/summary.json and " << out_dir << "/trajectory.csv (" << log.rows().size()
            << " rows)\n";
  return r.status == sim::FlightStatus::Ok ? 0 : kExitFlightNotOk;
}

int cmd_certify(const std::string& config_path, const std::string& out) {
  using namespace quadsim;
  const io::Config config = load(config_path);
  if (config.controller.type != io::ControllerConfig::Type::Kang)
    throw io::ConfigError("controller.type", "certify needs the \"kang\" controller");
  const sim::FlightModel model(config);
  const verify::Certificate& c = model.monitor_setup()->certificate;
  nlohmann::json j = verify::to_json(c);
  j["schema"] = "quadsim.certificate/1";
  j["config"] = config_path;
  if (out.empty()) std::cout << j.dump(2) << '\n';
  else io::write_json_atomic(out, j);
  std::fprintf(stderr,
               "certify %s: %s mode, residual %.1e, c = %.4f, 4c^2 = %.4f, eta*lambda_u*k_q = %.4f -> gain condition %s "
               "(ratio %.3f, lambda_u_min %.4f); gamma = %.4g 1/s\n",
               config_path.c_str(), c.dyn.position_mode ? "position" : "velocity", c.residual, c.c, c.four_c_sq,
               c.gain_lhs, c.gain_condition ? "HOLDS" : "FAILS", c.gain_ratio, c.lambda_u_min, c.gamma);
  return c.gain_condition ? 0 : kExitFlightNotOk;
}

struct McArgs {
  std::string config, output = "montecarlo.json", shard;
  long n = -1, seed = -1;
  int threads = 0;
  bool threads_given = false;
  bool quiet = false, progress = false;
};

int cmd_montecarlo(const McArgs& a) {
  using namespace quadsim;
  nlohmann::json doc = a.config.empty() ? io::parse_json_text(montecarlo::default_config_text()) : read_json_file(a.config);
  if (a.n == 0) throw io::ConfigError("--n", "must be >= 1 (got 0)");
  if (a.n > 100'000'000) throw io::ConfigError("--n", "must be <= 1e8 (got " + std::to_string(a.n) + ")");
  if ((a.threads_given && a.threads == 0) || a.threads < 0 || a.threads > 1024) throw io::ConfigError("--threads", "must be in [1, 1024] (got " + std::to_string(a.threads) + ")");
  if (doc.is_object() && doc.contains("montecarlo") && doc["montecarlo"].is_object()) {
    if (a.n > 0) doc["montecarlo"]["n"] = a.n;
    if (a.seed >= 0) doc["montecarlo"]["seed"] = a.seed;
  } else if (doc.is_object()) {
    if (a.n > 0) doc["montecarlo"]["n"] = a.n;
    if (a.seed >= 0) doc["montecarlo"]["seed"] = a.seed;
  }
  const std::string source = a.config.empty() ? "<embedded default>" : a.config;
  io::Config config;
  montecarlo::MonteCarloConfig mc;
  try {
    config = io::parse_config(doc, source);
    mc = montecarlo::parse_montecarlo(doc, config.simulation.divergence);
  } catch (const io::ConfigError& e) {
    throw e.with_source(source);
  }
  if (config.controller.type != io::ControllerConfig::Type::Kang)
    throw io::ConfigError("controller.type", source + ": montecarlo needs the \"kang\" controller");
  std::uint64_t k = 0, m = 1;
  if (!a.shard.empty()) {
    unsigned long long kk = 0, mm = 0;
    char extra = 0;
    if (std::sscanf(a.shard.c_str(), "%llu/%llu%c", &kk, &mm, &extra) != 2 || mm == 0 || kk == 0 || kk > mm)
      throw io::ConfigError("--shard", "must be K/M with 1 <= K <= M (got \"" + a.shard + "\")");
    k = kk - 1;
    m = mm;
  }
  // Fail on an unwritable output before flying for minutes.
  {
    const std::string probe = a.output + ".probe." + std::to_string(::getpid());
    std::FILE* f = std::fopen(probe.c_str(), "w");
    if (!f) throw io::OutputError("cannot write " + a.output + ": " + std::strerror(errno));
    std::fclose(f);
    std::remove(probe.c_str());
  }
  nlohmann::json resolved = io::to_json(config);
  resolved["montecarlo"] = montecarlo::to_json(mc);
  auto model = std::make_shared<const sim::FlightModel>(config);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  montecarlo::BatchOptions opt;
  opt.threads = static_cast<unsigned>(a.threads);
  opt.shard_index = k;
  opt.shard_count = m;
  opt.progress = !a.quiet && (a.progress || ::isatty(STDERR_FILENO));
  opt.stop = &g_stop;
  const montecarlo::BatchResult b = montecarlo::run_batch(model, mc, opt);
  std::size_t finished = 0;
  for (const auto& r : b.records) finished += r.done;
  const nlohmann::json timing = {{"wall_s", b.wall_s},
                                 {"cpu_s", b.cpu_s},
                                 {"threads", b.threads},
                                 {"flights_per_s", b.wall_s > 0 ? finished / b.wall_s : 0.0}};
  const nlohmann::json rep = montecarlo::build_report(*model, resolved, mc, b.records, b.complete, k, m, timing);
  io::write_json_atomic(a.output, rep);
  if (!a.quiet) {
    const auto& v = rep["verdict"];
    const std::string status = v["status"].get<std::string>();
    std::string detail;
    if (status == "fails")
      detail = std::to_string(v["runs_inside_with_a_failed_claim"].get<std::size_t>()) + " inside with a failed claim";
    else if (status == "inconclusive")
      detail = rep["inside_assumptions"]["count"].get<std::size_t>() == 0 ? "no run inside the assumptions"
                                                                           : "not judged inside: " + v["inconclusive_claims"].dump();
    else
      detail = "no failed claim inside";
    const std::size_t numerical = v["numerical_failures"].get<std::size_t>();
    if (numerical) detail += "; " + std::to_string(numerical) + " solver failure(s), not judged";
    std::fprintf(stderr, "%s: %zu/%llu runs%s in %.1f s (%.0f flights/s on %u threads); inside Theorem 2's assumptions: %zu; "
                 "Theorem 2 holds for all of them: %s (%s)\n",
                 a.output.c_str(), finished, static_cast<unsigned long long>(rep["shard"]["end"].get<std::uint64_t>() - rep["shard"]["begin"].get<std::uint64_t>()),
                 b.complete ? "" : " (INTERRUPTED: report marked complete=false)", b.wall_s,
                 timing["flights_per_s"].get<double>(), b.threads, rep["inside_assumptions"]["count"].get<std::size_t>(),
                 status == "holds" ? "yes" : status == "fails" ? "NO" : "INCONCLUSIVE", detail.c_str());
  }
  return b.complete ? 0 : 130;
}

int cmd_merge(const std::vector<std::string>& inputs, const std::string& out) {
  std::vector<nlohmann::json> shards;
  for (const auto& p : inputs) shards.push_back(read_json_file(p));
  nlohmann::json merged;
  try {
    merged = quadsim::montecarlo::merge_reports(shards);
  } catch (const std::runtime_error& e) {
    throw quadsim::io::ConfigError("", e.what());
  }
  quadsim::io::write_json_atomic(out, merged);
  std::fprintf(stderr, "merged %zu reports into %s (complete: %s)\n", inputs.size(), out.c_str(),
               merged["complete"].get<bool>() ? "yes" : "no");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim: batch simulator for the quaternion quadrotor controller of Kang, Sadegh & Urschel.\n"
               "Exit codes: 0 ok, 1 runtime or output error, 2 usage or configuration error, 3 a flight ended\n"
               "with a status other than ok (its summary is still written)."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("quadsim ") + QUADSIM_VERSION);

  std::string run_config, run_out = "out", run_replay;
  long run_index = -1;
  CLI::App* run = app.add_subcommand("run", "Fly one configuration; write DIR/summary.json (status, final state, claims,\n"
                                            "Lyapunov trace) and DIR/trajectory.csv (time series at simulation.output_rate_hz).");
  run->add_option("config", run_config, "Configuration file (JSON; see README 'Configuration')");
  run->add_option("-o,--output", run_out, "Output directory (created if missing)")->capture_default_str();
  run->add_option("--replay", run_replay, "Replay one run of a Monte-Carlo report (with --index) instead of a config");
  run->add_option("--index", run_index, "Run index to replay from --replay REPORT");

  std::string cert_config, cert_out;
  CLI::App* cert = app.add_subcommand("certify", "Lyapunov certificate of a configuration: P of (35), c = |PB|, Theorem 2's\n"
                                                 "gain condition, Theorem 1/2 rates, the |w~(0)| bound. Exit 0 if the gain\n"
                                                 "condition holds, 3 if not.");
  cert->add_option("config", cert_config, "Configuration file with controller.type \"kang\"")->required();
  cert->add_option("-o,--output", cert_out, "Write the certificate JSON here (default: stdout)");

  McArgs mc;
  CLI::App* mcc = app.add_subcommand("montecarlo", "Fly N random initial conditions (uniform SO(3) attitude, box position,\n"
                                                   "ball velocity and body rate) on a thread pool and report, per Theorem 2\n"
                                                   "claim, where it holds. Deterministic: depends only on config and seed.\n"
                                                   "Exit 0 when complete, 130 when interrupted (partial report written).");
  mcc->add_option("-c,--config", mc.config, "Configuration with a `montecarlo` section (default: the embedded study,\n"
                                            "= configs/montecarlo_default.json)");
  mcc->add_option("-n,--n", mc.n, "Number of runs (overrides montecarlo.n)");
  mcc->add_option("-s,--seed", mc.seed, "Seed (overrides montecarlo.seed)");
  CLI::Option* threads_opt = mcc->add_option("-j,--threads", mc.threads, "Worker threads (default: the hardware's cores)");
  mcc->add_option("-o,--output", mc.output, "Report file (written atomically)")->capture_default_str();
  mcc->add_option("--shard", mc.shard, "Run only slice K of M (K/M, 1-based); combine with `quadsim merge`");
  mcc->add_flag("-q,--quiet", mc.quiet, "No progress and no summary line on stderr");
  mcc->add_flag("--progress", mc.progress, "Progress on stderr even when it is not a terminal");

  std::vector<std::string> merge_in;
  std::string merge_out = "montecarlo.json";
  CLI::App* merge = app.add_subcommand("merge", "Combine shard reports of one study into the report a single run would give.");
  merge->add_option("reports", merge_in, "Shard reports")->required();
  merge->add_option("-o,--output", merge_out, "Merged report")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }

  try {
    if (*run) return cmd_run(run_config, run_out, run_replay, run_index);
    if (*cert) return cmd_certify(cert_config, cert_out);
    if (*mcc) {
      mc.threads_given = threads_opt->count() > 0;
      return cmd_montecarlo(mc);
    }
    if (*merge) return cmd_merge(merge_in, merge_out);
  } catch (const quadsim::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}
