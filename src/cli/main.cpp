// quadsim command line: parse, call the library, map errors to exit codes.
//   0 success; 1 runtime/output error; 2 usage or configuration error; 3 a flight ended not ok, the gain
//   condition fails (certify) or the study's verdict is "fails" (montecarlo); 130 montecarlo interrupted.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <charconv>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include "quadsim/io/config.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "quadsim/sim/summary.hpp"
#include "provenance.hpp"

namespace {

constexpr int kExitRuntime = 1;
constexpr int kExitUsage = 2;
constexpr int kExitFlightNotOk = 3;
constexpr int kExitInterrupted = 130;

constexpr std::uint64_t kMaxRuns = 100'000'000;        // montecarlo.n's range, as in parse_montecarlo
constexpr std::uint64_t kMaxSeed = std::uint64_t{1} << 62;  // montecarlo.seed's range, as in parse_montecarlo
constexpr std::uint64_t kMaxThreads = 1024;

/// Digits only, read in base 10: no sign, no spaces, no 0x; leading zeros are plain decimal ("010" = 10).
/// Empty if `text` is not such a number or does not fit in 64 bits.
std::optional<std::uint64_t> decimal(const std::string& text) {
  if (text.empty()) return std::nullopt;
  for (char ch : text)
    if (ch < '0' || ch > '9') return std::nullopt;
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, 10);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

/// A numeric command-line option: decimal, in [lo, hi], or a usage error naming the option,
/// e.g. `--n: must be a decimal integer in [1, 100000000] (got "-5")`.
std::uint64_t numeric_option(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi) {
  const std::optional<std::uint64_t> v = decimal(text);
  if (!v || *v < lo || *v > hi)
    throw quadsim::io::ConfigError(option, "must be a decimal integer in [" + std::to_string(lo) + ", " +
                                               std::to_string(hi) + "] (got \"" + text + "\")");
  return *v;
}

/// The seed exactly as the document states it. parse_montecarlo reads numbers through a double, which
/// cannot hold every integer above 2^53; the report must record (and the sampler use) the seed given.
void take_exact_seed(const nlohmann::json& doc, quadsim::montecarlo::MonteCarloConfig& mc) {
  if (!doc.is_object() || !doc.contains("montecarlo") || !doc["montecarlo"].is_object()) return;
  const nlohmann::json& m = doc["montecarlo"];
  if (!m.contains("seed")) return;
  const nlohmann::json& s = m["seed"];
  if (s.is_number_unsigned() || (s.is_number_integer() && s.get<std::int64_t>() >= 0)) {
    const std::uint64_t seed = s.get<std::uint64_t>();
    if (seed > kMaxSeed)
      throw quadsim::io::ConfigError("montecarlo.seed", "must be in [0, " + std::to_string(kMaxSeed) + "] (got " +
                                                            std::to_string(seed) + ")");
    mc.seed = seed;
  }
}

/// A word for a shell command line: as it is when it is safe, else in single quotes.
std::string shell_word(const std::string& w) {
  bool safe = !w.empty();
  for (char ch : w)
    safe = safe && (std::isalnum(static_cast<unsigned char>(ch)) || std::string("_./-+=:,@%").find(ch) != std::string::npos);
  if (safe) return w;
  std::string q = "'";
  for (char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

/// build_report writes each worst run's replay command with the placeholders REPORT and DIR; put in the
/// report's real path and a directory of its own per run (out/run_<index>), so the command can be pasted.
void fill_replay_commands(nlohmann::json& rep, const std::string& report_path) {
  if (!rep.contains("worst_runs") || !rep["worst_runs"].is_object()) return;
  for (auto& [claim, list] : rep["worst_runs"].items()) {
    (void)claim;
    if (!list.is_array()) continue;
    for (auto& item : list) {
      if (!item.is_object() || !item.contains("replay") || !item["replay"].is_string()) continue;
      const std::string dir = item.contains("index") && item["index"].is_number_integer()
                                  ? "out/run_" + std::to_string(item["index"].get<std::uint64_t>())
                                  : "out/replay";
      std::string cmd, word;
      std::istringstream in(item["replay"].get<std::string>());
      while (in >> word) {
        if (word == "REPORT") word = shell_word(report_path);
        else if (word == "DIR") word = shell_word(dir);
        cmd += (cmd.empty() ? "" : " ") + word;
      }
      item["replay"] = cmd;
    }
  }
}

/// A report file to be written: refused before any work when it cannot be a file.
void check_report_path(const std::string& path) {
  if (path.empty()) throw quadsim::io::ConfigError("--output", "must name a report file (got \"\")");
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw quadsim::io::ConfigError("--output", "\"" + path + "\" is a directory; give a file name, e.g. " +
                                                   (std::filesystem::path(path) / "montecarlo.json").string());
}

/// Loads a config; a ConfigError gets the file name in front ("config.json: vehicle.mass: ...").
/// `--set key.path=value` overrides (run, certify, montecarlo), in command-line order.
std::vector<std::string> g_overrides;

/// The --set option of run, certify and montecarlo (one text for the three).
void add_set_option(CLI::App& command) {
  command
      .add_option("--set", g_overrides,
                  "Override one config value, key.path=VALUE (VALUE as JSON; repeatable; validated like\n"
                  "the file and recorded in the resolved config), e.g. --set controller.k_q=2 --set controller.K_v[2]=3")
      ->type_name("KEY=VALUE");
}

/// Applies g_overrides to a config document. The value is JSON (1e-9, true, [1,2,3], {"a":1}, "text");
/// anything that is not JSON is taken as a string (transport). Paths are dot-separated keys with
/// optional [i] array indices (controller.K_v[1]); missing objects are created, and the result is
/// validated like the file itself (unknown keys refused with a did-you-mean).
void apply_overrides(nlohmann::json& doc) {
  for (const std::string& o : g_overrides) {
    const std::size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw quadsim::io::ConfigError("--set", "must be key.path=value, e.g. controller.k_q=2.0 (got \"" + o + "\")");
    const std::string path = o.substr(0, eq), text = o.substr(eq + 1);
    nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) value = text;
    nlohmann::json* cur = &doc;
    std::size_t i = 0;
    while (i < path.size()) {
      if (path[i] == '.') { ++i; continue; }
      if (path[i] == '[') {
        const std::size_t close = path.find(']', i);
        const std::optional<std::uint64_t> k = close == std::string::npos ? std::nullopt : decimal(path.substr(i + 1, close - i - 1));
        if (!k || !cur->is_array() || *k >= cur->size())
          throw quadsim::io::ConfigError("--set", "bad array index in \"" + path + "\" (the value there must be an array "
                                                  "and the index a decimal integer within it)");
        cur = &(*cur)[static_cast<std::size_t>(*k)];
        i = close + 1;
        continue;
      }
      const std::size_t end = path.find_first_of(".[", i);
      const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
      if (cur->is_null()) *cur = nlohmann::json::object();
      if (!cur->is_object())
        throw quadsim::io::ConfigError("--set", "\"" + path + "\": \"" + key + "\" is inside a value that is not an object");
      cur = &(*cur)[key];
      i = end == std::string::npos ? path.size() : end;
    }
    *cur = value;
  }
}

/// A `montecarlo` section, if present, is validated as `montecarlo` would, so that `run` and `certify`
/// refuse a config that a study would refuse.
quadsim::io::Config load(const std::string& path) {
  try {
    nlohmann::json doc = quadsim::io::load_config_document(path);
    apply_overrides(doc);
    quadsim::io::Config config = quadsim::io::parse_config(doc, path);
    if (doc.is_object() && doc.contains("montecarlo"))
      quadsim::montecarlo::parse_montecarlo(doc, config.simulation.divergence);
    return config;
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(path);
  }
}

/// The flight model of a config; its own errors (e.g. checks.lyapunov_Q's size) name the file too.
std::shared_ptr<const quadsim::sim::FlightModel> make_model(const quadsim::io::Config& config, const std::string& source) {
  try {
    return std::make_shared<const quadsim::sim::FlightModel>(config);
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(source);
  }
}

/// A config file's document with its `"vehicle": "FILE"` include resolved (as `run` reads it).
nlohmann::json read_config_document(const std::string& path) {
  try {
    return quadsim::io::load_config_document(path);
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(path);
  }
}

std::atomic<bool> g_stop{false};
/// First SIGINT/SIGTERM: stop handing out runs, finish the in-flight ones, write the partial report.
/// Second: stop at once (exit 130, no report; _exit is async-signal-safe).
extern "C" void on_signal(int) {
  if (g_stop.exchange(true)) _exit(130);
}

nlohmann::json read_json_file(const std::string& path) {
  try {
    return quadsim::io::parse_json_text(quadsim::io::read_text_file(path));
  } catch (const quadsim::io::ConfigError& e) {
    throw e.with_source(path);
  }
}

struct RunArgs {
  std::string config, output = "out", replay, index;
  bool config_given = false, replay_given = false, index_given = false;
};

int cmd_run(const RunArgs& a) {
  using namespace quadsim;
  if (a.replay_given && a.config_given)
    throw io::ConfigError("", "--replay and a CONFIG are mutually exclusive: a replay flies the config stored in the "
                              "report (give either CONFIG or --replay REPORT --index I)");
  if (a.replay_given && !a.index_given)
    throw io::ConfigError("", "--replay needs --index I, the run of the report to replay (0 <= I < the report's n)");
  if (a.index_given && !a.replay_given) throw io::ConfigError("", "--index needs --replay REPORT");
  if (!a.replay_given && !a.config_given)
    throw io::ConfigError("", "run needs a CONFIG file, or --replay REPORT --index I (see quadsim run --help)");
  const std::string& out_dir = a.output;
  const std::string& replay = a.replay;
  std::uint64_t index = 0;
  io::Config config;
  if (a.replay_given && !g_overrides.empty())
    throw io::ConfigError("--set", "does not apply to --replay: a replay flies the config stored in the report");
  if (a.replay_given) {
    const std::optional<std::uint64_t> i = decimal(a.index);
    if (!i) throw io::ConfigError("--index", "must be a decimal integer in [0, n), n = the report's number of runs (got \"" + a.index + "\")");
    index = *i;
    // Replays run `index` of a Monte-Carlo report alone: its resolved config and its sampled start.
    const nlohmann::json rep = read_json_file(replay);
    const std::string schema = rep.is_object() ? rep.value("schema", "") : "";
    if (schema != "quadsim.montecarlo/2" && schema != "quadsim.montecarlo/1")  // /1: only its config is read
      throw io::ConfigError("", replay + ": not a quadsim.montecarlo/2 report");
    montecarlo::MonteCarloConfig mc;
    try {
      config = io::parse_config(rep.at("config"), replay);
      mc = montecarlo::parse_montecarlo(rep.at("config"), config.simulation.divergence);
      take_exact_seed(rep.at("config"), mc);
    } catch (const io::ConfigError& e) {
      throw e.with_source(replay);
    }
    if (index >= mc.n)
      throw io::ConfigError("--index", "must be in [0, " + std::to_string(mc.n) + ") for " + replay + " (got \"" +
                                           a.index + "\")");
    config.initial_state = montecarlo::initial_state_of(mc, index);
  } else {
    config = load(a.config);
  }
  for (const auto& n : config.notes) std::cerr << config.source << ": note: " << n << '\n';
  auto model = make_model(config, a.replay_given ? replay : a.config);
  io::ensure_output_directory(out_dir);
  // Both outputs must be writable files before flying: a folder in the way would lose the summary.
  for (const char* name : {"summary.json", "trajectory.csv"}) {
    std::error_code ec;
    if (std::filesystem::is_directory(out_dir + "/" + name, ec))
      throw io::OutputError("--output: " + out_dir + "/" + name + " is a directory; nothing was written");
  }
  sim::Simulator simulator(model);
  sim::TrajectoryLog log;
  const sim::FlightResult r = simulator.fly(config.initial_state, &log);
  nlohmann::json summary = sim::flight_summary(r, *model);
  if (!g_overrides.empty()) summary["overrides"] = g_overrides;
  summary["provenance"] = quadsim::cli::provenance();  // left out of determinism comparisons
  if (a.replay_given) summary["replay"] = {{"report", replay}, {"index", index}};
  io::write_file_atomic(out_dir + "/trajectory.csv", [&](std::ostream& os) { log.write_csv(os); });
  {  // sidecar: each column's unit, for readers of the CSV
    nlohmann::json units = nlohmann::json::object();
    for (int i = 0; i < sim::TrajectoryLog::kColumns; ++i) units[sim::TrajectoryLog::columns()[i]] = sim::TrajectoryLog::units()[i];
    io::write_json_atomic(out_dir + "/trajectory.units.json", {{"file", "trajectory.csv"}, {"units", units}});
  }
  io::write_json_atomic(out_dir + "/summary.json", summary);
  std::cout << "status: " << summary["status"].get<std::string>();
  if (!r.message.empty()) std::cout << " (" << r.message << ")";
  std::cout << "\nwrote " << out_dir << "/summary.json and " << out_dir << "/trajectory.csv (" << log.rows().size()
            << " rows; units in trajectory.units.json)\n";
  return r.status == sim::FlightStatus::Ok ? 0 : kExitFlightNotOk;
}

int cmd_certify(const std::string& config_path, const std::string& out) {
  using namespace quadsim;
  const io::Config config = load(config_path);
  if (config.controller.type != io::ControllerConfig::Type::Kang)
    throw io::ConfigError("controller.type", "certify needs the \"kang\" controller (got \"open_loop\")").with_source(config_path);
  const auto model_ptr = make_model(config, config_path);
  const sim::FlightModel& model = *model_ptr;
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
  std::string config, output = "montecarlo.json", shard, n, seed, threads;
  bool n_given = false, seed_given = false, threads_given = false, shard_given = false;
  bool quiet = false, progress = false;
};

int cmd_montecarlo(const McArgs& a) {
  using namespace quadsim;
  if (a.quiet && a.progress) throw io::ConfigError("", "-q/--quiet and --progress are mutually exclusive");
  // Every number of the command line is checked (and named) before anything else is read.
  const std::optional<std::uint64_t> n = a.n_given ? std::optional(numeric_option("--n", a.n, 1, kMaxRuns)) : std::nullopt;
  const std::optional<std::uint64_t> seed =
      a.seed_given ? std::optional(numeric_option("--seed", a.seed, 0, kMaxSeed)) : std::nullopt;
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  std::uint64_t k = 0, m = 1;
  if (a.shard_given) {
    const std::size_t slash = a.shard.find('/');
    const std::optional<std::uint64_t> kk = slash == std::string::npos ? std::nullopt : decimal(a.shard.substr(0, slash));
    const std::optional<std::uint64_t> mm = slash == std::string::npos ? std::nullopt : decimal(a.shard.substr(slash + 1));
    if (!kk || !mm || *kk < 1 || *kk > *mm || *mm > kMaxRuns)
      throw io::ConfigError("--shard", "must be K/M, decimal integers with 1 <= K <= M <= " + std::to_string(kMaxRuns) +
                                           " (got \"" + a.shard + "\")");
    k = *kk - 1;
    m = *mm;
  }
  check_report_path(a.output);
  nlohmann::json doc =
      a.config.empty() ? io::parse_json_text(montecarlo::default_config_text()) : read_config_document(a.config);
  apply_overrides(doc);
  // (A `montecarlo` that is not an object is left for parse_montecarlo to refuse, naming it.)
  if (doc.is_object() && (!doc.contains("montecarlo") || doc["montecarlo"].is_object())) {
    if (n) doc["montecarlo"]["n"] = *n;
    if (seed) doc["montecarlo"]["seed"] = *seed;  // stored as an unsigned 64-bit integer
  }
  const std::string source = a.config.empty() ? "<embedded default>" : a.config;
  io::Config config;
  montecarlo::MonteCarloConfig mc;
  try {
    config = io::parse_config(doc, source);
    mc = montecarlo::parse_montecarlo(doc, config.simulation.divergence);
    take_exact_seed(doc, mc);
  } catch (const io::ConfigError& e) {
    throw e.with_source(source);
  }
  if (config.controller.type != io::ControllerConfig::Type::Kang)
    throw io::ConfigError("controller.type", "montecarlo needs the \"kang\" controller (got \"open_loop\")").with_source(source);
  // Fail on an unwritable output before flying for minutes.
  {
    const std::string probe = a.output + ".probe." + std::to_string(::getpid());
    std::FILE* f = std::fopen(probe.c_str(), "w");
    if (!f) throw io::OutputError("--output: cannot write " + a.output + ": " + std::strerror(errno));
    std::fclose(f);
    std::remove(probe.c_str());
  }
  // A study samples its own initial states: the config's initial_state is not used, so it is not
  // recorded either (the resolved reference carries its start position explicitly).
  nlohmann::json resolved = io::to_json(config);
  resolved.erase("initial_state");
  resolved["montecarlo"] = montecarlo::to_json(mc);
  const bool had_initial_state = doc.is_object() && doc.contains("initial_state");
  if (had_initial_state && !a.quiet)
    std::fprintf(stderr, "note: %s: initial_state is ignored: a study samples its own initial states (montecarlo.*)\n",
                 source.c_str());
  auto model = make_model(config, source);

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  montecarlo::BatchOptions opt;
  opt.threads = threads;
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
  nlohmann::json rep = montecarlo::build_report(*model, resolved, mc, b.records, b.complete, k, m, timing);
  // An interrupted study never replaces an existing file (it may be a complete report): its partial
  // report goes next to it.
  std::string output = a.output;
  if (!b.complete && std::filesystem::exists(output)) {
    output = a.output + ".partial.json";
    std::fprintf(stderr, "note: %s exists; the partial report is written to %s instead\n", a.output.c_str(), output.c_str());
  }
  fill_replay_commands(rep, output);
  if (!g_overrides.empty()) rep["overrides"] = g_overrides;
  rep["provenance"] = quadsim::cli::provenance();  // left out of determinism comparisons, like timing
  if (had_initial_state)
    rep["notes"] = {"initial_state of the config is ignored and not recorded: a study samples its own initial "
                    "states (montecarlo.*)"};
  io::write_json_atomic(output, rep);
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
                 output.c_str(), finished, static_cast<unsigned long long>(rep["shard"]["end"].get<std::uint64_t>() - rep["shard"]["begin"].get<std::uint64_t>()),
                 b.complete ? "" : " (INTERRUPTED: report marked complete=false)", b.wall_s,
                 timing["flights_per_s"].get<double>(), b.threads, rep["inside_assumptions"]["count"].get<std::size_t>(),
                 status == "holds" ? "yes" : status == "fails" ? "NO" : "INCONCLUSIVE", detail.c_str());
  }
  if (!b.complete) return kExitInterrupted;
  return rep["verdict"]["status"] == "fails" ? kExitFlightNotOk : 0;
}

/// One CSV field: numbers as JSON writes them (round-trip exact), booleans true/false, null empty (NaN
/// for pandas and R), strings quoted when they contain a comma, quote or newline.
std::string csv_field(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) return v.dump();
  const std::string t = v.is_string() ? v.get<std::string>() : v.dump();
  if (t.find_first_of(",\"\n\r") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// `quadsim export REPORT --csv FILE`: the report's per-run table, one row per run, with the run's
/// initial state (recomputed from the report's config and seed: the sampler is counter-based).
int cmd_export(const std::string& report_path, const std::string& csv_path) {
  using namespace quadsim;
  const nlohmann::json rep = read_json_file(report_path);
  if (!rep.is_object() || rep.value("schema", "") != "quadsim.montecarlo/2")
    throw io::ConfigError("", report_path + ": not a quadsim.montecarlo/2 report");
  montecarlo::MonteCarloConfig mc;
  try {
    const io::Config config = io::parse_config(rep.at("config"), report_path);
    mc = montecarlo::parse_montecarlo(rep.at("config"), config.simulation.divergence);
    take_exact_seed(rep.at("config"), mc);
  } catch (const io::ConfigError& e) {
    throw e.with_source(report_path);
  }
  const nlohmann::json& t = rep.at("runs");
  std::vector<std::string> cols;
  for (const auto& [name, col] : t.items())
    if (name != "index") cols.push_back(name);
  const std::size_t rows = t.at("index").size();
  const char* x0_cols[] = {"x0", "y0", "z0", "vx0", "vy0", "vz0", "qw0", "qx0", "qy0", "qz0", "wx0", "wy0", "wz0"};
  io::write_file_atomic(csv_path, [&](std::ostream& os) {
    os << "index";
    for (const char* c : x0_cols) os << ',' << c;
    for (const auto& c : cols) os << ',' << c;
    os << '\n';
    for (std::size_t i = 0; i < rows; ++i) {
      const std::uint64_t index = t["index"][i].get<std::uint64_t>();
      const io::InitialStateConfig x0 = montecarlo::initial_state_of(mc, index);
      const double v[13] = {x0.position_W.x(), x0.position_W.y(), x0.position_W.z(), x0.velocity_W.x(),
                            x0.velocity_W.y(), x0.velocity_W.z(), x0.attitude_WB.w(), x0.attitude_WB.x(),
                            x0.attitude_WB.y(), x0.attitude_WB.z(), x0.body_rate_B.x(), x0.body_rate_B.y(),
                            x0.body_rate_B.z()};
      os << index;
      for (double d : v) os << ',' << nlohmann::json(d).dump();
      for (const auto& c : cols) os << ',' << csv_field(t[c][i]);
      os << '\n';
    }
  });
  std::fprintf(stderr, "wrote %s (%zu runs, %zu columns)\n", csv_path.c_str(), rows, cols.size() + 14);
  return 0;
}

int cmd_merge(const std::vector<std::string>& inputs, const std::string& out, bool out_given) {
  check_report_path(out);
  std::error_code ec;
  if (!out_given && std::filesystem::exists(out, ec))
    throw quadsim::io::ConfigError("--output", out + " exists and merge replaces a file only when told to: give -o " +
                                                   out + " to replace it, or -o ANOTHER.json");
  std::vector<nlohmann::json> shards;
  for (const auto& p : inputs) shards.push_back(read_json_file(p));
  nlohmann::json merged;
  try {
    merged = quadsim::montecarlo::merge_reports(shards);
  } catch (const std::runtime_error& e) {
    throw quadsim::io::ConfigError("", e.what());
  }
  fill_replay_commands(merged, out);
  merged["provenance"] = quadsim::cli::provenance();
  quadsim::io::write_json_atomic(out, merged);
  std::fprintf(stderr, "merged %zu reports into %s (complete: %s)\n", inputs.size(), out.c_str(),
               merged["complete"].get<bool>() ? "yes" : "no");
  if (merged.contains("missing_shards")) {
    // Written (nothing lost), but not a success: name what is missing.
    std::fprintf(stderr, "error: merge: shard(s) %s of %s missing: %s is marked complete=false\n",
                 merged["missing_shards"]["indices"].dump().c_str(), merged["missing_shards"]["of"].dump().c_str(),
                 out.c_str());
    return kExitRuntime;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim: batch simulator for the quaternion quadrotor controller of Kang, Sadegh & Urschel.\n"
               "Exit codes: 0 ok; 1 runtime or output error; 2 usage or configuration error (the message names\n"
               "the option or JSON path); 3 a flight ended with a status other than ok (its summary is still\n"
               "written), certify found the gain condition fails, or montecarlo's verdict is \"fails\" (its\n"
               "complete report is still written); 130 montecarlo was interrupted (partial report written).\n"
               "Numbers on the command line are decimal integers: digits only, no sign; leading zeros are\n"
               "plain decimal (010 = 10)."};
  app.require_subcommand(1);
  quadsim::cli::set_command_line(argc, argv);
  app.set_version_flag("--version", quadsim::cli::version_text());

  RunArgs ra;
  CLI::App* run = app.add_subcommand("run", "Fly one configuration; write DIR/summary.json (status, final state, claims,\n"
                                            "Lyapunov trace) and DIR/trajectory.csv (time series at simulation.output_rate_hz).\n"
                                            "Either CONFIG, or --replay REPORT --index I (not both).\n"
                                            "Exit 0 if the flight ended ok, 3 if not (its summary is still written).");
  CLI::Option* run_config_opt =
      run->add_option("config", ra.config, "Configuration file (JSON; see README 'Configuration')")->type_name("CONFIG");
  run->add_option("-o,--output", ra.output, "Output directory (created if missing)")->type_name("DIR")->capture_default_str();
  add_set_option(*run);
  CLI::Option* replay_opt =
      run->add_option("--replay", ra.replay, "Replay one run of a Monte-Carlo report instead of a CONFIG: its resolved\n"
                                             "config and that run's sampled start, bit for bit. Needs --index.")
          ->type_name("REPORT");
  CLI::Option* index_opt =
      run->add_option("--index", ra.index, "Run to replay from --replay REPORT: decimal integer in [0, n), n = the\n"
                                           "report's number of runs (010 = 10). No default.")
          ->type_name("I");

  std::string cert_config, cert_out;
  CLI::App* cert = app.add_subcommand("certify", "Lyapunov certificate of a configuration: P of (35), c = |PB|, Theorem 2's\n"
                                                 "gain condition, Theorem 1/2 rates, the |w~(0)| bound. Exit 0 if the gain\n"
                                                 "condition holds, 3 if not.");
  cert->add_option("config", cert_config, "Configuration file with controller.type \"kang\"")->required();
  cert->add_option("-o,--output", cert_out, "Write the certificate JSON here (default: stdout)");
  add_set_option(*cert);

  McArgs mc;
  CLI::App* mcc = app.add_subcommand("montecarlo", "Fly N random initial conditions (uniform SO(3) attitude, box position,\n"
                                                   "ball velocity and body rate) on a thread pool and report, per Theorem 2\n"
                                                   "claim, where it holds. Deterministic: depends only on config and seed.\n"
                                                   "Exit codes: 0 the report is complete and its verdict (verdict.status) is\n"
                                                   "\"holds\" or \"inconclusive\"; 3 complete and \"fails\" (a run inside the\n"
                                                   "assumptions failed a claim); 130 interrupted (partial report written,\n"
                                                   "\"complete\": false); 2 a bad option or config, refused before any flight.\n"
                                                   "Numbers are decimal integers (digits only; 010 = 10).");
  mcc->add_option("-c,--config", mc.config, "Configuration with a `montecarlo` section (default: the embedded study,\n"
                                            "= configs/montecarlo_default.json)");
  CLI::Option* n_opt = mcc->add_option("-n,--n", mc.n, "Number of runs, in [1, 100000000] (default: montecarlo.n of the config)")
                           ->type_name("N");
  CLI::Option* seed_opt =
      mcc->add_option("-s,--seed", mc.seed, "Seed of the sampler, in [0, 4611686018427387904 = 2^62]\n"
                                            "(default: montecarlo.seed of the config)")
          ->type_name("SEED");
  CLI::Option* threads_opt =
      mcc->add_option("-j,--threads", mc.threads, "Worker threads, in [1, 1024] (default: the hardware's cores); the\n"
                                                  "report does not depend on it")
          ->type_name("THREADS");
  mcc->add_option("-o,--output", mc.output, "Report file (written atomically; a complete study replaces an existing\n"
                                            "file, an interrupted one writes FILE.partial.json beside it). Must not be\n"
                                            "a directory; checked before the first flight")
      ->type_name("FILE")
      ->capture_default_str();
  CLI::Option* shard_opt =
      mcc->add_option("--shard", mc.shard, "Run only slice K of M: K/M with 1 <= K <= M <= 100000000 (1-based;\n"
                                           "default 1/1, the whole study); combine the slices with `quadsim merge`")
          ->type_name("K/M");
  add_set_option(*mcc);
  mcc->add_flag("-q,--quiet", mc.quiet, "No progress and no summary line on stderr (not with --progress)");
  mcc->add_flag("--progress", mc.progress, "Progress on stderr even when it is not a terminal (not with --quiet)");

  std::vector<std::string> merge_in;
  std::string merge_out = "montecarlo.json";
  CLI::App* merge = app.add_subcommand("merge", "Combine shard reports of one study into the report a single run would give.\n"
                                                "Exit 0 when merged, 2 when the reports do not belong together, 1 when a shard is\n"
                                                "missing (the report is still written, marked complete: false).");
  merge->add_option("reports", merge_in, "Shard reports")->required();
  CLI::Option* merge_out_opt =
      merge->add_option("-o,--output", merge_out, "Merged report (default montecarlo.json, which merge refuses to replace\n"
                                                  "if it exists; an explicit -o FILE replaces FILE)")
          ->type_name("FILE");

  std::string export_in, export_csv;
  CLI::App* exp = app.add_subcommand("export", "Write a Monte-Carlo report's per-run table as CSV, one row per run with its\n"
                                               "initial state (x0..wz0: position [m], velocity [m/s], q_WB [w,x,y,z],\n"
                                               "body rate [rad/s]); empty fields are null (NaN), claim_* are true/false/empty\n"
                                               "(= not judged). For pandas: pd.read_csv(FILE).");
  exp->add_option("report", export_in, "A quadsim.montecarlo/2 report")->required()->type_name("REPORT");
  exp->add_option("--csv", export_csv, "CSV file to write (atomically)")->required()->type_name("FILE");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitUsage;
  }

  try {
    if (*run) {
      ra.config_given = run_config_opt->count() > 0;
      ra.replay_given = replay_opt->count() > 0;
      ra.index_given = index_opt->count() > 0;
      return cmd_run(ra);
    }
    if (*cert) return cmd_certify(cert_config, cert_out);
    if (*mcc) {
      mc.n_given = n_opt->count() > 0;
      mc.seed_given = seed_opt->count() > 0;
      mc.threads_given = threads_opt->count() > 0;
      mc.shard_given = shard_opt->count() > 0;
      return cmd_montecarlo(mc);
    }
    if (*merge) return cmd_merge(merge_in, merge_out, merge_out_opt->count() > 0);
    if (*exp) return cmd_export(export_in, export_csv);
  } catch (const quadsim::io::ConfigError& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitUsage;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << '\n';
    return kExitRuntime;
  }
  return kExitUsage;
}
