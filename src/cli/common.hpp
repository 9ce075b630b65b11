// What every quadsim subcommand shares: exit codes, strict numbers, --set overrides, loading a config
// with its errors naming the file, output-path checks, replay commands, the interrupt flag.
// One file per subcommand (cmd_*.cpp) registers its options and calls the library (LAYOUT.md, src/cli/).
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <atomic>
#include <filesystem>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/replay.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/sim/simulation.hpp"

namespace quadsim::cli {

/// Exit codes (README "Exit codes"; `quadsim --help`).
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;      ///< a runtime error, or an output that could not be written after the work
inline constexpr int kExitUsage = 2;        ///< a bad option, config or output path, refused before any work
inline constexpr int kExitNotOk = 3;        ///< a flight not ok / gain condition fails / study verdict "fails"
inline constexpr int kExitInterrupted = 130;

inline constexpr std::uint64_t kMaxRuns = 100'000'000;             ///< montecarlo.n's range, as in parse_montecarlo
using io::kMaxSeed;  // montecarlo.seed's range
inline constexpr std::uint64_t kMaxThreads = 1024;

/// A registered subcommand: its CLI11 app and what runs it once the command line is parsed.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command add_run(CLI::App& app);
Command add_certify(CLI::App& app);
Command add_montecarlo(CLI::App& app);
Command add_merge(CLI::App& app);
Command add_export(CLI::App& app);
Command add_config(CLI::App& app);
Command add_compare(CLI::App& app);
Command add_falsify(CLI::App& app);
Command add_sweep(CLI::App& app);
Command add_margin(CLI::App& app);
Command add_region(CLI::App& app);
Command add_show(CLI::App& app);

/// Digits only, read in base 10: no sign, no spaces, no 0x; leading zeros are plain decimal ("010" = 10).
/// Empty if `text` is not such a number or does not fit in 64 bits.
std::optional<std::uint64_t> decimal(const std::string& text);

/// A numeric command-line option: decimal, in [lo, hi], or a usage error naming the option,
/// e.g. `--n: must be a decimal integer in [1, 100000000] (got "-5")`.
std::uint64_t numeric_option(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi);

/// A real option in (lo, hi]: plain decimal notation (no sign), named in the error, e.g.
/// `--level: must be a number in (0, 1) (got "x")`; `range` is the interval as the error prints it.
double real_option(const std::string& option, const std::string& text, double lo, double hi, const char* range);

/// The shard of --shard K/M (K 1-based, decimal, 1 <= K <= M <= kMaxRuns) as (K−1, M); a usage error
/// naming --shard otherwise.
std::pair<std::uint64_t, std::uint64_t> parse_shard(const std::string& text);

using io::take_exact_seed;  // quadsim/io/montecarlo_config.hpp

using io::fill_replay_commands;  // quadsim/io/replay.hpp
using io::shell_word;

/// A report file to be written: refused (usage error naming `option`) before any work when it cannot be a
/// file (empty, a directory or a link to one, a symlink loop). "-" is standard output (docs/outputs_paths.md).
void check_report_path(const std::string& path, const std::string& option = "--output");

/// Refuses (usage error naming `option`) an output file that cannot be written, found before flying for
/// minutes: for a regular file (links followed), by creating and removing a probe beside the target (a
/// missing folder is created first); for a device or FIFO, by access(2); for "-", stdout must be open.
void probe_writable(const std::string& path, const std::string& option = "--output");

/// Where a command prints its table: stdout, or stderr when the report itself goes to stdout (`-o -`),
/// so that stdout holds the report alone.
std::ostream& table_stream(const std::string& report_path);

/// Short names of the claims for --claim: ud, q0, decay, lyapunov, converged (each for the kClaimNames
/// entry it begins), listed in claim_alias_help().
inline constexpr const char* kClaimAliases[][2] = {{"ud", "ud_bounded_away_from_zero"},
                                                  {"q0", "qtilde0_bounded_away_from_zero"},
                                                  {"qtilde0", "qtilde0_bounded_away_from_zero"},
                                                  {"decay", "exponential_decay"},
                                                  {"lyapunov", "lyapunov_nonincreasing"},
                                                  {"V", "lyapunov_nonincreasing"}};

/// The full claim name of a short name (kClaimAliases); any other text unchanged.
std::string canonical_claim(const std::string& name);

/// "ud = ud_bounded_away_from_zero, q0 = ..." for --help.
std::string claim_alias_help();

/// The --set overrides of this invocation, in command-line order.
std::vector<std::string>& overrides();

/// Adds the --set option (one text for run, certify and montecarlo).
void add_set_option(CLI::App& command);

/// Applies overrides() to a config document. The value is JSON (1e-9, true, [1,2,3], {"a":1}, "text");
/// anything that is not JSON is taken as a string. Paths are dot-separated keys with optional [i] array
/// indices (controller.K_v[1]); missing objects are created, and the result is validated like the file
/// itself (unknown keys refused with a did-you-mean).
void apply_overrides(nlohmann::json& doc);
/// One "key.path=VALUE" assignment (VALUE as JSON, or a bare string) applied to `doc`, as --set does.
void apply_assignment(nlohmann::json& doc, const std::string& assignment);

/// The shipped configs folder: $QUADSIM_CONFIG_DIR, ./configs, the executable's ../configs or ../../configs
/// (an installed or build tree), then the source tree this binary was built from. Throws ConfigError if none.
std::filesystem::path shipped_config_dir();

/// `what` itself when it is an existing file; else the shipped config of that name (NAME, NAME.json, or
/// configs/NAME.json given from outside the repository root) when there is one; else `what` unchanged
/// (so that reading it fails naming what was given).
std::string shipped_config_path(const std::string& what);

using io::fit_output_rate;  // quadsim/io/montecarlo_config.hpp

/// A config file's document with its `"vehicle": "FILE"` include resolved; errors name the file. A
/// shipped config's NAME is accepted (shipped_config_path).
nlohmann::json read_config_document(const std::string& path);

/// Loads, overrides and validates a config for `run` / `certify`. A `montecarlo` section, if present, is
/// validated as `montecarlo` would, so that `run` and `certify` refuse a config that a study would refuse.
io::Config load(const std::string& path);

/// The flight model of a config; its own errors (e.g. checks.lyapunov_Q's size) name the file too.
std::shared_ptr<const verify::CheckedModel> make_model(const io::Config& config, const std::string& source);

/// A JSON file (report, config); errors name the file.
nlohmann::json read_json_file(const std::string& path);

/// A study report's config and sampler (for replay, export, resume); errors name the report.
struct ReportStudy {
  io::Config config;
  montecarlo::MonteCarloConfig mc;
};
ReportStudy study_of_report(const nlohmann::json& rep, const std::string& report_path);

/// Set by the first SIGINT/SIGTERM (stop handing out runs, write the partial report); a second one
/// exits at once with 130 (no report).
std::atomic<bool>& stop_flag();
void install_interrupt_handlers();
/// Embedded in another process (the Python module): install_interrupt_handlers() then does nothing.
void set_embedded(bool embedded);

}  // namespace quadsim::cli
