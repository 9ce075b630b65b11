// `quadsim falsify` (issue 17): search the study's initial-state space for the flight that minimises a
// claim's robustness margin, and write a report whose best flight `quadsim run --replay` flies again.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>

#include "common.hpp"
#include "falsify_report.hpp"
#include "provenance.hpp"
#include "quadsim/io/json_util.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/falsify.hpp"
#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/montecarlo/rate_refinement.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"

namespace quadsim::cli {
namespace {

using nlohmann::json;

constexpr std::uint64_t kMaxBudget = 10'000'000;

struct FalsifyArgs {
  std::string config, config_option, claim, budget = "500", seed = "1", method = "default", threads, output = "falsify.json";
  std::string parallel_starts = "1";
  std::string refine = std::to_string(montecarlo::kDefaultRefinementLevels);
  bool threads_given = false, inside_only = false, go_on = false, quiet = false, progress = false, json = false;
};

/// Every claim any controller's claim set has, per set: "kang: a, b; lee: c, d; generic (every controller): e, f".
std::string claim_list() {
  auto join = [](const char* const* names, int n) {
    std::string s;
    for (int i = 0; i < n; ++i) s += (s.empty() ? "" : ", ") + std::string(names[i]);
    return s;
  };
  return "kang: " + join(verify::kClaimNames, verify::kClaimCount) + "; lee: " +
         join(verify::kLeeClaimNames, verify::kLeeClaimCount) + "; generic (every controller): " +
         join(verify::kGenericClaimNames, verify::kGenericClaimCount);
}

/// The claim is some claim set's (checked before the config is read; membership in this controller's set after).
bool known_claim(const std::string& name) {
  for (const char* n : verify::kClaimNames) if (name == n) return true;
  for (const char* n : verify::kLeeClaimNames) if (name == n) return true;
  for (const char* n : verify::kGenericClaimNames) if (name == n) return true;
  return false;
}

/// claim_index on the model, or a usage error naming the set and its claims.
int claim_of_model(const verify::CheckedModel& model, const std::string& name, const std::string& source) {
  const int c = montecarlo::claim_index(model, name);
  if (c >= 0) return c;
  std::string set;
  for (const std::string& n : model.claim_names()) set += (set.empty() ? "" : ", ") + n;
  throw io::ConfigError("--claim", "\"" + name + "\" is not in this controller's claim set (" +
                                       std::string(model.claim_set_name()) + " and the generic claims: " + set + ")")
      .with_source(source);
}

std::string method_list() {
  std::string s;
  for (const auto& m : montecarlo::search_methods()) s += (s.empty() ? "" : ", ") + std::string(m.name);
  return s;
}

/// A number of the report for people: 4 significant digits, -inf and +inf without quotes; `null_text`
/// for null (a margin's null is +inf: not judged).
std::string for_people(const json& v, const char* null_text) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return null_text;
  if (!v.is_number()) return v.dump();
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v.get<double>());
  return b;
}

int cmd_falsify(FalsifyArgs a) {
  if (!a.config_option.empty()) {
    if (!a.config.empty())
      throw io::ConfigError("-c/--config", "give the config once, as CONFIG or with -c (got \"" + a.config + "\" and \"" +
                                               a.config_option + "\")");
    a.config = a.config_option;
  }
  a.claim = canonical_claim(a.claim);
  if (a.quiet && a.progress) throw io::ConfigError("", "-q/--quiet and --progress are mutually exclusive");
  // Every option is checked (and named) before the config is read or anything flies.
  if (!known_claim(a.claim)) throw io::ConfigError("--claim", "must be one of " + claim_list() + " (got \"" + a.claim + "\")");
  const std::optional<montecarlo::SearchMethod> method = montecarlo::search_method_from(a.method);
  if (!method) throw io::ConfigError("--method", "must be one of " + method_list() + " (got \"" + a.method + "\")");
  const std::uint64_t budget = numeric_option("--budget", a.budget, 1, kMaxBudget);
  const std::uint64_t seed = numeric_option("--seed", a.seed, 0, kMaxSeed);
  const std::uint64_t parallel_starts =
      numeric_option("--parallel-starts", a.parallel_starts, 1, montecarlo::kMaxParallelStarts);
  if (parallel_starts > 1 && *method != montecarlo::SearchMethod::Default)
    throw io::ConfigError("--parallel-starts", "runs the default method's Subplex runs in lockstep: only with --method "
                                               "default (got --method " + a.method + ")");
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  const int refine_levels =
      static_cast<int>(numeric_option("--refine-rate", a.refine, 0, montecarlo::kMaxRefinementLevels));
  check_report_path(a.output);

  nlohmann::json doc =
      a.config.empty() ? io::parse_json_text(io::default_config_text()) : read_config_document(a.config);
  apply_overrides(doc);
  const std::string source = a.config.empty() ? "<embedded default>" : a.config;
  io::Config config;
  montecarlo::MonteCarloConfig mc;
  try {
    config = io::parse_config(doc, source);
    mc = io::parse_montecarlo(doc, config.simulation.divergence);
  } catch (const io::ConfigError& e) {
    throw e.with_source(source);
  }
  // As montecarlo: the search flies the study's space, not the config's initial_state.
  json resolved = io::to_json(config);
  resolved.erase("initial_state");
  resolved["montecarlo"] = montecarlo::to_json(mc);
  json notes = json::array();
  if (doc.is_object() && doc.contains("initial_state")) {
    notes.push_back("initial_state of the config is ignored and not recorded: the search flies the study's space (montecarlo.*)");
    if (!a.quiet) std::fprintf(stderr, "note: %s: initial_state is ignored: the search flies the study's space (montecarlo.*)\n", source.c_str());
  }
  if (refine_levels > 0 && std::ldexp(config.controller.rate_hz, refine_levels) > sim::kMaxControllerRateHz)
    throw io::ConfigError("--refine-rate", "controller.rate_hz = " + hz_text(config.controller.rate_hz) + " Hz x 2^" +
                                               std::to_string(refine_levels) + " is above the controller's limit of 1e5 Hz; "
                                               "give a smaller K (0 disables the refinement)");
  const montecarlo::SearchSpace space_check(mc.sampler);
  if (space_check.dim() == 0)
    throw io::ConfigError("montecarlo", "nothing to search: the study randomises no quantity (fixed attitude, zero box and "
                                        "radii)").with_source(source);
  probe_writable(a.output);
  auto model = make_model(config, source);
  const int claim = claim_of_model(*model, a.claim, source);

  montecarlo::FalsifyEvaluator ev(model, mc.sampler, claim, a.inside_only, threads);
  install_interrupt_handlers();
  montecarlo::SearchOptions opt;
  opt.method = *method;
  opt.budget = budget;
  opt.seed = seed;
  opt.parallel_starts = static_cast<std::size_t>(parallel_starts);
  opt.stop_at_violation = !a.go_on && !a.inside_only;  // --inside-only spends the budget: it reports the worst inside
  opt.stop = &stop_flag();
  opt.stop_when_margin_constant = true;  // a margin without signal: say so and stop (report margin_constant)
  const bool show = a.progress || (!a.quiet && ::isatty(STDERR_FILENO));
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  double last_line = -1e300;
  if (show)
    opt.progress = [&](std::uint64_t done, std::uint64_t total) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!terminal && done != total && el - last_line < 10.0) return;
      last_line = el;
      std::fprintf(stderr, "%s[falsify] %llu/%llu flights  %.1f flights/s%s", terminal ? "\r" : "",
                   static_cast<unsigned long long>(done), static_cast<unsigned long long>(total), el > 0 ? done / el : 0.0,
                   terminal ? "   " : "\n");
      std::fflush(stderr);
    };
  const montecarlo::SearchResult r = montecarlo::search(space_check.dim(), ev.evaluator(), opt);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (show && terminal) std::fprintf(stderr, "\n");

  // The flights the search used are the first r.evaluations of ev.flights() (submission order).
  const auto& flights = ev.flights();
  json history = json::array();
  for (double h : r.history) history.push_back(margin_json(h));
  json best = nullptr;
  std::string replay;
  if (r.best_evaluation) {
    best = flight_json(ev.space(), r.best_point, flights.at(r.best_evaluation - 1), r.best_evaluation);
    replay = "quadsim run --replay " + shell_word(a.output) + " -o out/falsify_best";
    best["replay"] = replay;
  }
  // Rate refinement of a violating best flight: the hold's effect, or the continuous-time loop's? A few
  // flights, on the pool but stored by rate, so the report does not depend on -j. Not after an interrupt.
  std::optional<montecarlo::RateRefinement> refinement;
  const auto t_refine = std::chrono::steady_clock::now();
  const bool best_violates = r.best_evaluation && flights.at(r.best_evaluation - 1).violated();
  if (best_violates && refine_levels > 0 && r.stopped != "interrupted") {
    if (show) std::fprintf(stderr, "[falsify] rate refinement: the best flight at %d rates\n", refine_levels + 1);
    refinement = montecarlo::refine_rate(config, config.checks, montecarlo::to_initial_state(ev.space().at(r.best_point.data())),
                                         a.claim, refine_levels, ev.threads(), &stop_flag());
  } else if (best_violates && refine_levels > 0) {
    notes.push_back("rate refinement skipped: the search was interrupted");
  }
  const double refine_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_refine).count();
  const bool interrupted = r.stopped == "interrupted" || (refinement && !refinement->complete);
  // Inside / outside: the lowest margin among the flights of each kind (whatever the mode).
  json by_assumptions = json::object();
  for (const verify::Tristate t : {verify::Tristate::True, verify::Tristate::False, verify::Tristate::Unknown}) {
    std::uint64_t count = 0, violations = 0, at = 0;
    double lowest = std::numeric_limits<double>::infinity();
    for (std::uint64_t k = 0; k < r.evaluations; ++k) {
      const auto& f = flights[k];
      if (f.assumptions != t) continue;
      ++count;
      violations += f.violated();
      if (at == 0 || f.margin < lowest) {
        lowest = f.margin;
        at = k + 1;
      }
    }
    by_assumptions[verify::assumptions_name(t)] = {{"flights", count},
                                           {"violations", violations},
                                           {"lowest_margin", margin_json(lowest)},
                                           {"lowest_margin_evaluation", at ? json(at) : json(nullptr)}};
  }
  const bool violation = r.first_violation.has_value();
  double threshold = std::nan("");  // the claim's threshold, from the first flight that judged it
  for (std::uint64_t k = 0; k < r.evaluations && std::isnan(threshold); ++k)
    if (std::isfinite(flights[k].verdict.threshold)) threshold = flights[k].verdict.threshold;
  json rep = {
      {"schema", "quadsim.falsify/1"},
      {"complete", !interrupted},
      {"config_hash", montecarlo::config_hash(resolved)},
      {"config", resolved},
      {"claim", a.claim},
      {"threshold", util::finite_or_null(threshold)},
      {"method", a.method},
      {"parallel_starts", parallel_starts},
      {"seed", seed},
      {"budget", budget},
      {"inside_only", a.inside_only},
      {"stop_at_violation", opt.stop_at_violation},
      {"search_space", {{"dim", ev.space().dim()}, {"coordinates", ev.space().coordinate_names()},
                        {"map", "SearchSpace (search_space.hpp): uniform points of [0,1]^dim push forward to the study's "
                                "distribution; attitude by Shoemake's u1,u2,u3 (tilt 180 deg at u1 = 0), ball radius R u^(1/3)"}}},
      {"margin_definition",
       "(value - threshold)/|threshold| for the lower-bound claims (ud, qtilde0), (threshold - value)/|threshold| for the "
       "upper-bound ones (lyapunov_nonincreasing, converged), the deciding rule's for exponential_decay; negative exactly "
       "when the monitor's verdict is fails, +inf (null) when not judged"},
      {"flights_used", r.evaluations},
      {"flights_flown", r.submitted},
      {"flights_counting",
       "flights_used: the search's evaluations, the first flights_used of those flown, in order; the budget, the "
       "history and flights_to_first_violation count these. flights_flown: every flight handed to the thread pool; a "
       "batch is flown to its end, so flights after the first violation in its batch are flown but not used"},
      {"stopped", r.stopped},
      {"margin_constant", r.margin_constant},
      {"violation_found", violation},
      {"flights_to_first_violation", violation ? json(*r.first_violation) : json(nullptr)},
      {"batches", r.batches},
      {"batches_to_first_violation", violation ? json(r.first_violation_batch) : json(nullptr)},
      {"counterexample_to_theorem2", a.inside_only && violation},
      {"rate_refinement", refinement ? refinement_json(*refinement) : json(nullptr)},
      {"continuous_time_counterexample",
       a.inside_only && violation && refinement && refinement->result.kind == montecarlo::RefinementKind::Persists},
      {"best", best},
      {"by_assumptions", by_assumptions},
      {"history", {{"best_margin", history},
                   {"meaning", std::string(a.inside_only ? "best margin among the flights inside the assumptions after each flight"
                                                         : "best margin after each flight") +
                                  " (null: none judged yet; \"-inf\": a failure without a distance)"}}},
      {"timing", {{"wall_s", wall}, {"threads", ev.threads()}, {"flights_per_s", wall > 0 ? r.submitted / wall : 0.0},
                  {"rate_refinement_s", refine_wall}}}};
  if (!overrides().empty()) rep["overrides"] = overrides();
  if (!notes.empty()) rep["notes"] = notes;
  rep["provenance"] = provenance();  // left out of determinism comparisons, like timing
  io::write_json_atomic(a.output, rep);

  std::FILE* const tout = io::writes_to_stdout(a.output) ? stderr : stdout;  // the report alone on stdout
  if (a.json) {
    if (!io::writes_to_stdout(a.output)) std::cout << rep.dump(2) << '\n';  // with -o -, once
  } else if (!a.quiet) {
    std::fprintf(tout, "%s: claim %s, method %s, seed %llu%s: %llu of %llu flights used (%s)\n", source.c_str(), a.claim.c_str(),
                a.method.c_str(), static_cast<unsigned long long>(seed), a.inside_only ? ", inside the assumptions only" : "",
                static_cast<unsigned long long>(r.evaluations), static_cast<unsigned long long>(budget), r.stopped.c_str());
    if (r.margin_constant)
      std::printf("stopped: the margin of %s is %s for each of the first %llu flights, bit for bit: it does not vary "
                  "over the search space, so there is nothing to search on (report: margin_constant true)\n",
                  a.claim.c_str(), margin_json(r.best_objective).dump().c_str(),
                  static_cast<unsigned long long>(montecarlo::kMarginProbe));
    if (violation) {
      // Inside the assumptions the sampled flight contradicts the theorem; whether the continuous-time
      // claim does is the rate refinement's answer (below), so this line does not prejudge it.
      std::string inside;
      if (a.inside_only) {
        // Theorem 2 (Kang) or the claim's proposition (Lee): whose assumptions the start is inside.
        const std::string stmt = model->statement_name();
        const auto kind = refinement ? std::optional(refinement->result.kind) : std::nullopt;
        inside = ": inside " + stmt + "'s assumptions" +
                 (kind == montecarlo::RefinementKind::SampledData
                      ? " at the sampled rate (a sampled-data effect: see the rate refinement)"
                  : kind == montecarlo::RefinementKind::Persists
                      ? ", a candidate counterexample to the continuous-time " +
                            std::string(stmt == "Theorem 2" ? "theorem" : "claim")
                      : ", a counterexample to " + std::string(stmt == "Theorem 2" ? "the theorem" : "it") +
                            " as sampled");
      }
      std::fprintf(tout, "violation (%s) at flight %llu%s\n", a.claim.c_str(), static_cast<unsigned long long>(*r.first_violation),
                  inside.c_str());
    }
    else
      std::fprintf(tout, "no violation in %llu flights\n", static_cast<unsigned long long>(r.evaluations));
    if (!best.is_null())
      std::fprintf(tout, "best flight: #%llu, margin %s, value %s against threshold %s, %s, status %s, %s the assumptions\n"
                  "  tilt %.1f deg, body rate %.3f rad/s, speed %.3f m/s\n  replay: %s\n",
                  static_cast<unsigned long long>(r.best_evaluation), for_people(best["margin"], "+inf (not judged)").c_str(),
                  for_people(best["value"], "-").c_str(), for_people(best["threshold"], "-").c_str(), best["verdict"].get<std::string>().c_str(),
                  best["status"].get<std::string>().c_str(), best["assumptions"].get<std::string>().c_str(),
                  best["tilt0_deg"].get<double>(), best["body_rate0"].get<double>(), best["speed0"].get<double>(),
                  replay.c_str());
    else
      std::fprintf(tout, "no flight %s\n", a.inside_only ? "inside the assumptions: nothing to report" : "judged the claim");
    if (refinement)
      std::fprintf(tout, "%s\n", refinement_line(*refinement, a.inside_only, flights.at(r.best_evaluation - 1).assumptions).c_str());
  }
  if (!a.quiet)
    std::fprintf(stderr, "%s: %llu flights in %.1f s on %u threads\n", a.output.c_str(),
                 static_cast<unsigned long long>(r.submitted), wall, ev.threads());
  if (interrupted) return kExitInterrupted;
  return violation ? kExitNotOk : kExitOk;
}

}  // namespace

Command add_falsify(CLI::App& app) {
  auto a = std::make_shared<FalsifyArgs>();
  std::string claims_help, methods_help;
  claims_help = "  " + claim_list() + "\n";
  for (const auto& m : montecarlo::search_methods()) {
    std::string name = m.name;
    name.resize(12, ' ');
    methods_help += "  " + name + m.description + "\n";
  }
  CLI::App* f = app.add_subcommand(
      "falsify",
      "Search the Monte-Carlo study's initial-state space (attitude, position box, velocity and body-rate\n"
      "balls) for the flight that minimises a claim's robustness margin, and report it.\n"
      "The margin of a flight is (value - threshold)/|threshold| for the claims that need a value above\n"
      "their threshold (ud_bounded_away_from_zero, qtilde0_bounded_away_from_zero), (threshold - value)/\n"
      "|threshold| for those that need it below (lyapunov_nonincreasing, converged), and the deciding\n"
      "rule's for exponential_decay: negative exactly when the monitor's verdict is `fails` (a violation),\n"
      "+inf when the claim is not judged (solver failure): never a violation.\n"
      "The space is the unit box [0,1]^12 (default study): Shoemake's three uniforms for the attitude\n"
      "(covering SO(3) exactly; tilt 180 deg at u1 = 0), one per position axis, radius/polar/azimuth per\n"
      "ball; uniform points of the box are exactly the study's distribution, so `--method uniform` is a\n"
      "Monte-Carlo study.\n"
      "Claims (--claim):\n" + claims_help +
      "Methods (--method):\n" + methods_help +
      "It stops at the first violation (unless --continue). --inside-only hunts counterexamples to\n"
      "Theorem 2: flights outside its assumptions (||omega_tilde(0)|| above its bound) are penalised and\n"
      "never reported as the best, and the whole budget is spent; the report gives the worst flight inside.\n"
      "--parallel-starts K (default method) runs K Subplex runs in lockstep, one point of each per batch,\n"
      "so K flights share the threads where one run flies one at a time: fewer batches (wall time on K\n"
      "or more cores), usually more flights; K = 1 is the sequential method.\n"
      "Rate refinement (--refine-rate K, default 3): when the best flight violates the claim, its start is\n"
      "flown again at controller.rate_hz x 2^k (k = 0..K), everything else unchanged. As the period shrinks\n"
      "the sampled loop tends to the continuous-time closed loop the theorem is about, so a violation that\n"
      "vanishes is the zero-order hold's (\"sampled_data\"), one that persists with an undiminished margin\n"
      "(\"persists\") a candidate counterexample of the continuous-time claim; else \"inconclusive\".\n"
      "continuous_time_counterexample = --inside-only, a violation, and \"persists\".\n"
      "Deterministic: depends on config, claim, method, seed, budget, --parallel-starts, --inside-only and\n"
      "--refine-rate, never on -j.\n"
      "Writes FILE (schema quadsim.falsify/1): the best flight (its initial state, margin, verdict, inside\n"
      "or outside the assumptions, and a `quadsim run --replay FILE` command), the flights to the first\n"
      "violation, the margin history (best so far per flight), the rate refinement (null without a violation).\n"
      "Exit codes: 0 no violation found; 3 a violation found (with --inside-only: inside the assumptions);\n"
      "2 a bad option, config or output path, refused before any flight; 1 a runtime error; 130 interrupted\n"
      "(the report of the flights flown is written, \"complete\": false).\n"
      "Examples: quadsim falsify --claim ud_bounded_away_from_zero -o out/falsify.json\n"
      "          quadsim run --replay out/falsify.json -o out/falsify_best\n"
      "          quadsim falsify --claim ud_bounded_away_from_zero --inside-only --budget 1500 -o out/inside.json");
  f->add_option("config", a->config, "Configuration with a `montecarlo` section, as for montecarlo (default: the\n"
                                     "embedded study = configs/montecarlo_default.json); controller \"kang\" only")
      ->type_name("CONFIG");
  f->add_option("-c,--config", a->config_option, "The configuration, as CONFIG (for the same form as montecarlo -c)")
      ->type_name("CONFIG");
  f->add_option("--claim", a->claim, "The claim to falsify (one of the names above; " + claim_alias_help() + ")")
      ->type_name("NAME")
      ->required();
  f->add_option("--budget", a->budget, "Flights, in [1, 10000000], counted exactly")->type_name("N")->capture_default_str();
  f->add_option("-s,--seed", a->seed, "Seed of the method's random choices, in [0, 2^62]")->type_name("S")->capture_default_str();
  f->add_option("--method", a->method, "Search method (above)")->type_name("M")->capture_default_str();
  f->add_option("--parallel-starts", a->parallel_starts, "Default method: Subplex runs in lockstep, in [1, 64] (see above)")
      ->type_name("K")
      ->capture_default_str();
  f->add_flag("--inside-only", a->inside_only, "Only flights inside Theorem 2's assumptions count (see above)");
  f->add_flag("--continue", a->go_on, "Spend the whole budget instead of stopping at the first violation");
  f->add_option("--refine-rate", a->refine,
                "Rate refinement of a violating best flight: fly its start again at controller.rate_hz x 2^k,\n"
                "k = 0..K, K in [0, 6] (0: off), and classify the violation (see above)")
      ->type_name("K")
      ->capture_default_str();
  CLI::Option* threads_opt =
      f->add_option("-j,--threads", a->threads, "Worker threads, in [1, 1024] (default: the cores); the report does\n"
                                                "not depend on it")
          ->type_name("T");
  f->add_option("-o,--output", a->output, "Report file (written atomically; a missing folder is created; must not be\n"
                                          "a directory; checked before the first flight; - = stdout, the summary then\n"
                                          "on stderr; docs/outputs_paths.md)")
      ->type_name("FILE")
      ->capture_default_str();
  add_set_option(*f);
  f->add_flag("-q,--quiet", a->quiet, "No progress and no summary (not with --progress)");
  f->add_flag("--progress", a->progress, "Progress on stderr even when it is not a terminal");
  f->add_flag("--json", a->json, "Print the report JSON on stdout instead of the summary");
  return {f, [a, threads_opt] {
            a->threads_given = threads_opt->count() > 0;
            return cmd_falsify(*a);
          }};
}

}  // namespace quadsim::cli
