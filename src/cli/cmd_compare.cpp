// `quadsim compare`: the same sampled starts under several configurations, one report and a table.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common.hpp"
#include "report_print.hpp"
#include "provenance.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/compare.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

struct CompareArgs {
  std::vector<std::string> configs;
  std::string output = "compare.json", n, seed, threads, resume;
  bool n_given = false, seed_given = false, threads_given = false, quiet = false, json = false;
};

std::string percent(const nlohmann::json& fraction) {
  if (!fraction.is_number()) return "-";
  char b[16];
  std::snprintf(b, sizeof b, "%.1f%%", 100.0 * fraction.get<double>());
  return b;
}

/// "a 110 of 300, b 108 of 300 starts finished": what an interrupted comparison flew, per configuration.
std::string finished_text(const nlohmann::json& rep) {
  std::string t;
  for (const auto& e : rep["configurations"])
    t += (t.empty() ? "" : ", ") + e["name"].get<std::string>() + " " + e.value("finished", nlohmann::json(0)).dump() +
         " of " + rep["n"].dump();
  return t + " starts finished";
}

}  // namespace

void print_compare(std::ostream& os, const nlohmann::json& rep, const std::string& path) {
  os << path << ": " << rep["n"] << " sampled starts (seed " << rep["seed"] << ") under " << rep["configurations"].size()
     << " configurations" << (rep["complete"].get<bool>() ? "" : " (INCOMPLETE: " + finished_text(rep) + ")") << "\n";
  std::vector<std::string> head = {"configuration", "controller", "recovered"};
  const auto& bins = rep["tilt_bins_deg"];
  for (std::size_t b = 0; b + 1 < bins.size(); ++b)
    head.push_back(number_cell(bins[b]) + "-" + number_cell(bins[b + 1]) + "deg");
  for (const char* h : {"min|u_d| min", "t_rec median", "t_rec p95", "alt lost p95", "peak rotor max", "at limit p95 [s]"})
    head.push_back(h);
  TextTable t(head);
  for (const auto& e : rep["configurations"]) {
    std::vector<std::string> row = {e["name"], e["controller"], percent(e["recovered_fraction"])};
    for (const auto& b : e["recovered_by_tilt"])  // the fraction and its counts (recovered/runs in the bin)
      row.push_back(percent(b["fraction"]) + " " + b["recovered"].dump() + "/" + b["runs"].dump());
    const auto& d = e["distributions"];
    row.push_back(number_cell(d["min_ud_norm"].value("min", nlohmann::json())));
    row.push_back(number_cell(d["recovery_time"].value("median", nlohmann::json())));
    row.push_back(number_cell(d["recovery_time"].value("p95", nlohmann::json())));
    row.push_back(number_cell(d["altitude_lost"].value("p95", nlohmann::json())));
    row.push_back(number_cell(d["peak_rotor_speed"].value("max", nlohmann::json())));
    row.push_back(number_cell(d["time_at_rotor_limit"].value("p95", nlohmann::json())));
    t.add(row);
  }
  t.print(os);
  const auto& c = rep["criteria"];
  os << "recovered: status ok and, at the end, |x - x_r| <= " << number_cell(c["position"]) << " m, |v - v_r| <= "
     << number_cell(c["velocity"]) << " m/s, tilt <= " << number_cell(c["tilt_deg"]) << " deg, |w| <= "
     << number_cell(c["body_rate"]) << " rad/s; t_rec: from then on [s]; alt lost [m]; rotor speeds [rad/s]\n";
}

namespace {

int cmd_compare(const CompareArgs& a) {
  const std::optional<std::uint64_t> n = a.n_given ? std::optional(numeric_option("--n", a.n, 1, kMaxRuns)) : std::nullopt;
  const std::optional<std::uint64_t> seed =
      a.seed_given ? std::optional(numeric_option("--seed", a.seed, 0, kMaxSeed)) : std::nullopt;
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  check_report_path(a.output);
  std::vector<montecarlo::CompareEntry> entries;
  montecarlo::CompareSettings settings;
  for (std::size_t i = 0; i < a.configs.size(); ++i) {
    const std::string& path = a.configs[i];
    nlohmann::json doc = read_config_document(path);
    apply_overrides(doc);
    if (const std::string fit = fit_output_rate(doc); !fit.empty() && !a.quiet)
      std::fprintf(stderr, "note: %s: %s\n", path.c_str(), fit.c_str());
    montecarlo::CompareEntry e;
    e.source = path;
    e.name = std::filesystem::path(path).stem().string();
    io::Config config;
    try {
      config = io::parse_config(doc, path);
      // The sampled starts are the first config's (its montecarlo section, or the default study's);
      // the others' montecarlo sections are validated but not used.
      montecarlo::MonteCarloConfig mc = io::parse_montecarlo(doc, config.simulation.divergence);
      if (i == 0) {
        take_exact_seed(doc, mc);
        settings.sampling = mc;
      }
    } catch (const io::ConfigError& err) {
      throw err.with_source(path);
    }
    if (config.controller.type == io::ControllerConfig::Type::OpenLoop)
      throw io::ConfigError("controller.type", "compare needs closed-loop controllers (got \"open_loop\")").with_source(path);
    for (const auto& other : entries)
      if (other.name == e.name)
        throw io::ConfigError("", "two configurations are named \"" + e.name + "\" (" + other.source + ", " + path +
                                      "): give files different names");
    e.resolved = io::to_json(config);
    e.resolved.erase("initial_state");
    const auto checked = make_model(config, path);
    e.model = checked->flight_ptr();  // compare judges recovery, not Kang's claims
    if (const auto* lee = checked->lee_monitor_setup()) e.lee_monitor = *lee;  // Lee's propositions, per run
    e.tracking = checked->checks().tracking;
    e.world = !config.world_departures().empty();
    entries.push_back(std::move(e));
  }
  if (n) settings.sampling.n = *n;
  if (seed) settings.sampling.seed = *seed;
  probe_writable(a.output);
  install_interrupt_handlers();
  const montecarlo::CompareResult res = montecarlo::run_compare(
      entries, settings, threads, !a.quiet && ::isatty(STDERR_FILENO), &stop_flag());
  nlohmann::json rep = montecarlo::compare_report(entries, settings, res);
  rep["timing"] = {{"wall_s", res.wall_s}, {"threads", res.threads}};
  if (!overrides().empty()) rep["overrides"] = overrides();
  rep["provenance"] = provenance();
  std::string output = a.output;
  if (!res.complete && io::replaces_existing_file(output)) output += ".partial.json";
  io::write_json_atomic(output, rep);
  if (a.json) {
    if (!io::writes_to_stdout(output)) std::cout << rep.dump(2) << '\n';  // with -o -, once
  } else if (!a.quiet) {
    print_compare(table_stream(output), rep, output);  // on stderr when the report is on stdout
  }
  if (!res.complete) {
    if (!a.quiet)
      std::fprintf(stderr, "%s: INTERRUPTED: %s; report marked complete=false. compare has no --resume: run the "
                   "same command again for the complete comparison\n", output.c_str(), finished_text(rep).c_str());
    return kExitInterrupted;
  }
  return kExitOk;
}

}  // namespace

Command add_compare(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmp = app.add_subcommand(
      "compare", "Fly the same sampled initial states under each CONFIG (controllers kang, lee, px4; DT shaping,\n"
                 "actuator or rotor lag on/off) and compare, per configuration: the fraction recovered (overall\n"
                 "and by initial tilt), min |desired thrust vector|, recovery time, altitude lost, peak rotor\n"
                 "speed and time at the rotor limit, control effort. The starts are sampled as the first CONFIG's\n"
                 "montecarlo section says (default: the default study's). Deterministic; exit 0, 2 for a bad\n"
                 "option or config, 130 interrupted by SIGINT/SIGTERM (partial report written, \"complete\": false,\n"
                 "each configuration's \"finished\" starts; compare has no --resume: run the command again).\n"
                 "Example: quadsim compare configs/compare/*.json -n 200 -o out/compare.json");
  cmp->add_option("configs", a->configs, "Flight configurations (closed-loop controllers; files or shipped NAMEs)")
      ->type_name("CONFIG");
  CLI::Option* n_opt = cmp->add_option("-n,--n", a->n, "Sampled starts, in [1, 100000000] (default: montecarlo.n of the first CONFIG)")
                           ->type_name("N");
  CLI::Option* seed_opt = cmp->add_option("-s,--seed", a->seed, "Seed of the sampler (default: the first CONFIG's)")->type_name("SEED");
  CLI::Option* threads_opt =
      cmp->add_option("-j,--threads", a->threads, "Worker threads (default: the hardware's cores); the report does not depend on it")
          ->type_name("THREADS");
  cmp->add_option("-o,--output", a->output, "Report file (written atomically; - = stdout, the table\n"
                                                   "then on stderr; docs/outputs_paths.md)")->type_name("FILE")->capture_default_str();
  add_set_option(*cmp);
  CLI::Option* resume_opt =
      cmp->add_option("--resume", a->resume, "Not supported: an interrupted comparison is not continued (montecarlo's\n"
                                             "--resume is); run the same command again")
          ->type_name("PARTIAL.json");
  cmp->add_flag("-q,--quiet", a->quiet, "No progress and no table");
  cmp->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {cmp, [a, n_opt, seed_opt, threads_opt, resume_opt] {
            if (resume_opt->count() > 0)
              throw io::ConfigError("--resume", "compare cannot continue an interrupted comparison (only montecarlo "
                                                "--resume can): run the same compare command again");
            if (a->configs.empty()) throw io::ConfigError("configs", "compare needs at least one CONFIG (a file or a shipped NAME)");
            a->n_given = n_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            return cmd_compare(*a);
          }};
}

}  // namespace quadsim::cli
