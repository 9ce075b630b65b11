// `quadsim montecarlo`: a study of sampled initial states on the thread pool, one report; `--resume`
// flies what an interrupted study left; `--until-bound P` flies in blocks until the failure probability
// is bounded below P (until_bound.cpp); `--importance ce` is its own estimate (cmd_importance.cpp).
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "common.hpp"
#include "importance_cli.hpp"
#include "provenance.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/study_refinement.hpp"
#include "quadsim/verify/assumptions.hpp"
#include "table.hpp"
#include "until_bound.hpp"

namespace quadsim::cli {
namespace {

struct McArgs {
  std::string config, output = "montecarlo.json", shard, n, seed, threads, resume, until_bound, confidence, max_n;
  std::string refine_rate = std::to_string(montecarlo::kStudyRefinementLevels),
              refine_max = std::to_string(montecarlo::kStudyRefinementMaxRuns);
  bool n_given = false, seed_given = false, threads_given = false, shard_given = false, output_given = false,
       resume_given = false, until_bound_given = false, confidence_given = false, max_n_given = false;
  bool quiet = false, progress = false, json = false;
  ImportanceArgs imp;  ///< --importance ce and its options (cmd_importance.cpp)
};

/// What a study flies: the model, its sampling, the resolved config to record, and (resume) what is done.
struct Study {
  std::string source;  ///< the config file, "<embedded default>", or the partial report
  io::Config config;
  montecarlo::MonteCarloConfig mc;
  nlohmann::json resolved;
  nlohmann::json notes = nlohmann::json::array();
  nlohmann::json overrides = nlohmann::json::array();
  std::uint64_t shard_index = 0, shard_count = 1;
  std::vector<montecarlo::RunRecord> prior;
  std::optional<UntilBound> bound;  ///< resume of an interrupted --until-bound study: its stored rule
};

/// A new study from -c CONFIG (or the embedded default), -n, -s, --shard and --set.
Study new_study(const McArgs& a) {
  // (-n and -s as plain values beside their *_given flags: GCC 12 sees a std::optional here as maybe unset.)
  const std::uint64_t n = a.n_given ? numeric_option("--n", a.n, 1, kMaxRuns) : 0;
  const std::uint64_t seed = a.seed_given ? numeric_option("--seed", a.seed, 0, kMaxSeed) : 0;
  Study s;
  if (a.shard_given) std::tie(s.shard_index, s.shard_count) = parse_shard(a.shard);
  check_report_path(a.output);
  nlohmann::json doc =
      a.config.empty() ? io::parse_json_text(io::default_config_text()) : read_config_document(a.config);
  apply_overrides(doc);
  // (A `montecarlo` that is not an object is left for parse_montecarlo to refuse, naming it.)
  if (doc.is_object() && (!doc.contains("montecarlo") || doc["montecarlo"].is_object())) {
    if (a.n_given) doc["montecarlo"]["n"] = n;
    if (a.seed_given) doc["montecarlo"]["seed"] = seed;  // stored as an unsigned 64-bit integer
  }
  s.source = a.config.empty() ? "<embedded default>" : a.config;
  io::StudyDocument d = io::parse_study(doc, s.source);
  s.config = std::move(d.config);
  s.mc = d.mc;
  s.resolved = std::move(d.resolved);
  if (!a.quiet)
    for (const std::string& note : d.notes)
      std::fprintf(stderr, "note: %s: %s\n", s.source.c_str(),
                   note.rfind("initial_state", 0) == 0
                       ? "initial_state is ignored: a study samples its own initial states (montecarlo.*)"
                       : note.c_str());
  s.notes = std::move(d.notes);
  for (const auto& o : overrides()) s.overrides.push_back(o);
  return s;
}

/// The study an interrupted report left: its resolved config, shard, notes and overrides, and its runs.
Study resumed_study(const McArgs& a) {
  const char* clash = a.config.size() ? "-c/--config" : a.n_given ? "--n" : a.seed_given ? "--seed"
                      : a.shard_given ? "--shard" : !overrides().empty() ? "--set" : nullptr;
  if (clash)
    throw io::ConfigError("--resume", std::string("not with ") + clash + ": a resumed study flies the config, seed and "
                                      "shard stored in the partial report");
  const nlohmann::json rep = read_json_file(a.resume);
  ReportStudy st = study_of_report(rep, a.resume);
  if (rep.value("complete", true))
    throw io::ConfigError("--resume", a.resume + " is a complete report: nothing to resume");
  // Its runs were flown with the config its hash was taken of: an edited config would mix two studies.
  if (!rep.contains("config_hash") || rep["config_hash"] != montecarlo::config_hash(rep.at("config")))
    throw io::ConfigError("--resume", a.resume + ": its config does not match its config_hash (" +
                                          rep.value("config_hash", nlohmann::json("none")).dump() + " vs " +
                                          montecarlo::config_hash(rep.at("config")) + "): the partial report was "
                                          "edited, and its runs would mix two configurations; start a new study");
  Study s;
  s.source = a.resume;
  s.config = std::move(st.config);
  s.mc = st.mc;
  s.resolved = rep.at("config");
  if (rep.contains("notes")) s.notes = rep["notes"];
  if (rep.contains("overrides")) s.overrides = rep["overrides"];
  try {
    s.shard_index = rep.at("shard").at("index").get<std::uint64_t>() - 1;
    s.shard_count = rep.at("shard").at("count").get<std::uint64_t>();
    s.prior = montecarlo::records_from_report(rep);
  } catch (const nlohmann::json::exception& e) {
    throw io::ConfigError("--resume", a.resume + ": its shard or per-run table is unreadable (" + e.what() + ")");
  }
  // An interrupted --until-bound study goes on as the sequential study it was (same schedule, target,
  // confidence and cap), not as a fixed-n study of the look it was cut in.
  if (rep.contains("until_bound")) s.bound = stored_until_bound(rep["until_bound"], a.resume);
  return s;
}

/// Where the report goes: -o FILE; when resuming without -o, the file the interrupted study meant
/// (X for X.partial.json, else the partial report itself).
std::string output_of(const McArgs& a) {
  if (!a.resume_given || a.output_given) return a.output;
  const std::string suffix = ".partial.json";
  const std::string& r = a.resume;
  if (r.size() > suffix.size() && r.compare(r.size() - suffix.size(), suffix.size(), suffix) == 0)
    return r.substr(0, r.size() - suffix.size());
  return r;
}

/// A resumed study writes its report to `target`: when that file exists and is not the partial report
/// itself, it must be a report of the same study (same config_hash, seed and shard), or the resume is
/// refused before flying (it would replace another study silently).
void check_resume_target(const std::string& target, const McArgs& a) {
  std::error_code ec;
  if (!std::filesystem::exists(target, ec) || std::filesystem::equivalent(target, a.resume, ec)) return;
  const nlohmann::json partial = read_json_file(a.resume);
  nlohmann::json there;
  try {
    there = read_json_file(target);
  } catch (const io::ConfigError&) {
    there = nullptr;
  }
  auto same = [&](const char* k) { return there.is_object() && there.contains(k) && there[k] == partial.at(k); };
  if (same("config_hash") && same("seed") && same("shard") && same("n")) return;
  throw io::ConfigError("--resume", target + " exists and is not a report of the study " + a.resume +
                                        " resumes (config_hash, seed, n or shard differ): give -o FILE for the "
                                        "finished report, or remove " + target);
}

int cmd_montecarlo(const McArgs& a) {
  if (a.quiet && a.progress) throw io::ConfigError("", "-q/--quiet and --progress are mutually exclusive");
  // Every number of the command line is checked (and named) before anything else is read.
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  const int refine_levels = static_cast<int>(numeric_option("--refine-rate", a.refine_rate, 0, montecarlo::kMaxRefinementLevels));
  const std::size_t refine_max = numeric_option("--refine-max", a.refine_max, 1, 100000);
  if (!a.until_bound_given && (a.confidence_given || a.max_n_given))
    throw io::ConfigError(a.confidence_given ? "--confidence" : "--max-n", "needs --until-bound P");
  if (a.until_bound_given && a.shard_given)
    throw io::ConfigError("--until-bound", "not with --shard: a sequential study decides its own size from all its "
                                           "runs in order, so it is not split into shards");
  if (a.until_bound_given && a.resume_given)
    throw io::ConfigError("--until-bound", "not with --resume: a resumed --until-bound study goes on with the target, "
                                           "confidence and cap stored in its partial report");
  if (a.until_bound_given && a.n_given && a.max_n_given)
    throw io::ConfigError("--until-bound", "-n/--n and --max-n both set the cap on the runs: give one");
  if (a.imp.enabled()) {  // cross-entropy importance sampling: its own report (cmd_importance.cpp)
    const char* clash = a.n_given ? "-n/--n" : a.shard_given ? "--shard" : a.resume_given ? "--resume"
                        : a.until_bound_given ? "--until-bound" : nullptr;
    if (clash)
      throw io::ConfigError("--importance", std::string("not with ") + clash + ": an importance estimate sizes itself "
                                            "with --is-level-size and --is-budget and is neither sharded nor resumed");
    McArgs b = a;
    b.output = a.output_given ? a.output : "importance.json";
    const Study s = new_study(b);
    return run_importance(a.imp, {s.source, s.config, s.mc, s.resolved, s.notes, s.overrides, threads, b.output,
                                  a.quiet, a.progress, a.json});
  }
  std::optional<UntilBound> bound;
  if (a.until_bound_given)
    bound = UntilBound{probability_option("--until-bound", a.until_bound),
                  a.confidence_given ? probability_option("--confidence", a.confidence) : 0.95,
                  a.max_n_given ? numeric_option("--max-n", a.max_n, 1, kMaxRuns) : 0};
  Study s = a.resume_given ? resumed_study(a) : new_study(a);
  if (s.bound) bound = s.bound;
  if (bound && bound->cap == 0) bound->cap = s.mc.n;  // the cap: --max-n, else -n or montecarlo.n
  const std::string target = output_of(a);
  check_report_path(target);
  if (a.resume_given && !a.output_given) check_resume_target(target, a);
  probe_writable(target);  // an unwritable output is refused before flying for minutes
  auto model = make_model(s.config, s.source);
  if (const auto f = model->monitor_setup() ? verify::config_failed_assumptions(*model->monitor_setup())
                                            : std::vector<std::string>{};
      !f.empty())
    std::fprintf(stderr, "warning: %s: no run can be inside Theorem 2's assumptions (false for the config: %s)\n",
                 s.source.c_str(), verify::join_names(f, ", ").c_str());

  install_interrupt_handlers();
  montecarlo::BatchOptions opt;
  opt.threads = threads;
  opt.shard_index = s.shard_index;
  opt.shard_count = s.shard_count;
  opt.progress = !a.quiet && (a.progress || ::isatty(STDERR_FILENO));
  opt.stop = &stop_flag();
  opt.prior = a.resume_given ? &s.prior : nullptr;
  montecarlo::BatchResult b;
  nlohmann::json until;  // --until-bound: its rule, looks and outcome
  if (bound) {
    b = run_until_bound(model, s.mc, opt, *bound, until);
    // The report is the study of the runs flown: montecarlo.n is their number (so --resume, replay and
    // merge read it as the fixed-n study it equals, run for run).
    s.resolved["montecarlo"] = montecarlo::to_json(s.mc);
  } else {
    b = montecarlo::run_batch(model, s.mc, opt);
  }
  std::size_t finished = 0;
  for (const auto& r : b.records) finished += r.done;
  const std::size_t flown = finished - s.prior.size();
  const nlohmann::json timing = {{"wall_s", b.wall_s},
                                 {"cpu_s", b.cpu_s},
                                 {"threads", b.threads},
                                 {"flights_per_s", b.wall_s > 0 ? flown / b.wall_s : 0.0}};
  nlohmann::json rep =
      montecarlo::build_report(*model, s.resolved, s.mc, b.records, b.complete, s.shard_index, s.shard_count, timing);
  // Rate refinement of the runs inside that fail a claim, once the study is complete (nothing is added
  // when no run inside fails, so such a report is unchanged, or with --refine-rate 0).
  if (b.complete)
    montecarlo::add_rate_refinement(rep, *model, s.config, s.config.checks, s.mc, b.records, refine_levels, refine_max,
                                    threads, &stop_flag(), [&](std::size_t max_runs, std::uint64_t violations, int levels) {
                                      if (!a.quiet)
                                        std::fprintf(stderr, "[montecarlo] rate refinement: up to %zu of %llu "
                                                     "violation(s) inside at %d higher rates\n", max_runs,
                                                     static_cast<unsigned long long>(violations), levels);
                                    });
  if (a.resume_given) rep["timing"]["resumed_from"] = {{"report", a.resume}, {"runs_taken", s.prior.size()}};
  if (bound) add_until_bound(rep, until, bound->confidence);
  // An interrupted study never replaces an existing file (it may be a complete report), unless that
  // file is the partial report this study resumed: its partial report goes next to it.
  std::string output = target;
  std::error_code ec;
  const bool is_resumed_file = a.resume_given && std::filesystem::equivalent(target, a.resume, ec);
  if (!b.complete && io::replaces_existing_file(output) && !is_resumed_file) {
    output = target + ".partial.json";
    std::fprintf(stderr, "note: %s exists; the partial report is written to %s instead\n", target.c_str(), output.c_str());
  }
  fill_replay_commands(rep, output);
  if (!s.overrides.empty()) rep["overrides"] = s.overrides;
  rep["provenance"] = provenance();  // left out of determinism comparisons, like timing
  if (!s.notes.empty()) rep["notes"] = s.notes;
  io::write_json_atomic(output, rep);
  if (a.json) {
    if (!io::writes_to_stdout(output)) std::cout << rep.dump(2) << '\n';  // with -o -, once
  } else if (!a.quiet) {
    print_study(table_stream(output), rep, output);  // on stderr when the report is on stdout
    if (rep.contains("rate_refinement") && rep["rate_refinement"].contains("text"))
      table_stream(output) << "rate refinement: " << rep["rate_refinement"]["text"].get<std::string>() << '\n';
  }
  // The partial report a finished resume consumed is removed when this study wrote it beside its target
  // (X.partial.json for X): every run of it is in the complete report.
  if (a.resume_given && b.complete && !is_resumed_file && a.resume == target + ".partial.json") {
    std::filesystem::remove(a.resume, ec);
    if (!ec && !a.quiet) std::fprintf(stderr, "note: removed %s: its runs are in %s\n", a.resume.c_str(), output.c_str());
  }
  if (!a.quiet)
    std::fprintf(stderr, "%s: %zu runs flown%s in %.1f s (%.0f flights/s on %u threads)%s\n", output.c_str(), flown,
                 a.resume_given ? (" (" + std::to_string(s.prior.size()) + " taken from " + a.resume + ")").c_str() : "",
                 b.wall_s, timing["flights_per_s"].get<double>(), b.threads,
                 b.complete ? "" : "; INTERRUPTED: report marked complete=false, continue with --resume");
  if (bound && !a.quiet && until.contains("text"))
    std::fprintf(stderr, "until-bound: stopped at look %s (%s runs): %s; %s\n", until["stopped_at_look"].dump().c_str(),
                 std::to_string(s.mc.n).c_str(),
                 until["stopped"] == "bound" ? "bound below the target"
                 : until["stopped"] == "failure" ? "a run inside the assumptions failed a claim"
                                                 : "the cap is reached before the bound is below the target",
                 until["text"].get<std::string>().c_str());
  if (!b.complete) return kExitInterrupted;
  if (bound && until["stopped"] == "cap") return kExitNotOk;  // the bound asked for was not reached
  return rep["verdict"]["status"] == "fails" ? kExitNotOk : kExitOk;
}

}  // namespace

Command add_montecarlo(CLI::App& app) {
  auto a = std::make_shared<McArgs>();
  CLI::App* mcc = app.add_subcommand("montecarlo", "Fly N random initial conditions (uniform SO(3) attitude, box position,\n"
                                                   "ball velocity and body rate) on a thread pool and report, per Theorem 2\n"
                                                   "claim, where it holds; print the verdict and the claim table (--json: the\n"
                                                   "report instead). Deterministic: depends only on config and seed.\n"
                                                   "Exit codes: 0 the report is complete and its verdict (verdict.status) is\n"
                                                   "\"holds\" or \"inconclusive\"; 3 complete and \"fails\" (a run inside the\n"
                                                   "assumptions failed a claim); 130 interrupted (partial report written,\n"
                                                   "\"complete\": false; continue it with --resume); 2 a bad option, config or\n"
                                                   "output path, refused before any flight. Numbers are decimal integers\n"
                                                   "(digits only; 010 = 10). With --until-bound, 3 also when the cap is\n"
                                                   "reached before the bound is below P.\n"
                                                   "Examples: quadsim montecarlo -n 200 -o out/mc.json\n"
                                                   "          quadsim montecarlo -c configs/tilt30_recovery.json -n 4 -o out/t30.json\n"
                                                   "          quadsim montecarlo --resume out/mc.json.partial.json\n"
                                                   "          quadsim montecarlo --until-bound 1e-3 --max-n 100000 -o out/b.json\n"
                                                   "          quadsim montecarlo --importance ce --claim ud_bounded_away_from_zero -o out/is.json");
  mcc->add_option("-c,--config", a->config, "Configuration with a `montecarlo` section (default: the embedded study,\n"
                                            "= configs/montecarlo_default.json; a missing section or key means the\n"
                                            "default study's value)");
  CLI::Option* n_opt = mcc->add_option("-n,--n", a->n, "Number of runs, in [1, 100000000] (default: montecarlo.n of the config)")
                           ->type_name("N");
  CLI::Option* seed_opt =
      mcc->add_option("-s,--seed", a->seed, "Seed of the sampler, in [0, 4611686018427387904 = 2^62]\n"
                                            "(default: montecarlo.seed of the config)")
          ->type_name("SEED");
  CLI::Option* threads_opt =
      mcc->add_option("-j,--threads", a->threads, "Worker threads, in [1, 1024] (default: the hardware's cores); the\n"
                                                  "report does not depend on it")
          ->type_name("THREADS");
  CLI::Option* out_opt =
      mcc->add_option("-o,--output", a->output, "Report file (written atomically; a complete study replaces an existing\n"
                                                "file, an interrupted one writes FILE.partial.json beside it). Must not be\n"
                                                "a directory; checked before the first flight. With --resume the default\n"
                                                "is the file the interrupted study meant (X for X.partial.json). - = stdout\n"
                                                "(the table then goes to stderr); a device, FIFO or symlink target is\n"
                                                "written, never replaced (docs/outputs_paths.md)")
          ->type_name("FILE")
          ->capture_default_str();
  CLI::Option* shard_opt =
      mcc->add_option("--shard", a->shard, "Run only slice K of M: K/M with 1 <= K <= M <= 100000000 (1-based;\n"
                                           "default 1/1, the whole study); combine the slices with `quadsim merge`")
          ->type_name("K/M");
  CLI::Option* resume_opt =
      mcc->add_option("--resume", a->resume, "Continue an interrupted study from its partial report: fly only the runs\n"
                                             "it lacks, with its stored config, seed and shard (not with -c, -n, -s,\n"
                                             "--shard or --set). The finished report equals an uninterrupted one's\n"
                                             "(timing and provenance aside). An interrupted --until-bound study goes\n"
                                             "on as one, with its stored target, confidence and cap")
          ->type_name("PARTIAL.json");
  CLI::Option* until_opt =
      mcc->add_option("--until-bound", a->until_bound,
                      "Fly in blocks (runs 0..n-1 in order; looks after 100, 200, 400, ... runs) until the\n"
                      "upper confidence bound on the probability that a run inside the assumptions\n"
                      "fails a Theorem 2 claim is below P, a run inside fails, or the cap (-n,\n"
                      "montecarlo.n or --max-n) is reached. The bound is an alpha-spending sequence of\n"
                      "Clopper-Pearson bounds (look j spends alpha*6/(pi^2 j^2)), valid although the study\n"
                      "stops on its own results. P strictly between 0 and 1; not with --shard, nor with\n"
                      "--resume (which continues an interrupted one with its stored rule)")
          ->type_name("P");
  CLI::Option* conf_opt =
      mcc->add_option("--confidence", a->confidence, "Confidence of --until-bound's bound, in (0, 1) (default 0.95)")
          ->type_name("C");
  CLI::Option* max_n_opt =
      mcc->add_option("--max-n", a->max_n, "Cap on the runs of --until-bound, in [1, 100000000] (default: -n or\n"
                                           "montecarlo.n; not with -n)")
          ->type_name("N");
  mcc->add_option("--refine-rate", a->refine_rate,
                  "Rate refinement of the violations inside: each run inside the assumptions that fails a claim\n"
                  "of the theorem's statement is flown again at controller.rate_hz x 2^k, k = 1..K, and classified\n"
                  "sampled_data (the hold's effect) / persists / inconclusive; the verdict says which. K in [0, 6]\n"
                  "(0: off); kang only")
      ->type_name("K")
      ->capture_default_str();
  mcc->add_option("--refine-max", a->refine_max, "Refine at most this many violations (the first by index)")
      ->type_name("M")
      ->capture_default_str();
  add_importance_options(*mcc, a->imp);
  add_set_option(*mcc);
  mcc->add_flag("-q,--quiet", a->quiet, "No progress, no table and no summary line (not with --progress)");
  mcc->add_flag("--progress", a->progress, "Progress on stderr even when it is not a terminal (not with --quiet)");
  mcc->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {mcc, [a, n_opt, seed_opt, threads_opt, shard_opt, out_opt, resume_opt, until_opt, conf_opt, max_n_opt] {
            a->until_bound_given = until_opt->count() > 0;
            a->confidence_given = conf_opt->count() > 0;
            a->max_n_given = max_n_opt->count() > 0;
            a->n_given = n_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            a->shard_given = shard_opt->count() > 0;
            a->output_given = out_opt->count() > 0;
            a->resume_given = resume_opt->count() > 0;
            return cmd_montecarlo(*a);
          }};
}

}  // namespace quadsim::cli
