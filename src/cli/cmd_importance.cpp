// `quadsim montecarlo --importance ce` (importance_cli.hpp): cross-entropy importance sampling of each
// claim's failure probability, its own report "quadsim.importance/1".
//
// Why its own schema and not a section of "quadsim.montecarlo/2": a study report is a table of
// independent draws from the study's distribution, and everything built on it assumes so (merge,
// --resume, export, the Clopper–Pearson intervals, the verdict, stability_gate). The flights of an
// importance estimate are drawn from fitted proposals and count only through their weights; putting
// them in that table would make every one of those tools silently wrong.
#include "importance_cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>

#include "common.hpp"
#include "report_print.hpp"
#include "provenance.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/montecarlo/pareto_k.hpp"
#include "quadsim/montecarlo/search_space.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

namespace imp = montecarlo::importance;

/// The claims --importance can estimate on `model`: every claim of its set and the generic ones.
std::string claim_list(const verify::CheckedModel& model) {
  std::string s;
  for (const std::string& n : model.claim_names()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

/// The claims of --claim as indices into model.claim_names(), in that order. Default: Kang's ‖u_d‖ and
/// q̃0 claims (the rare events of Theorem 2) on the kang controller, `recovered` on any other.
std::vector<int> parse_claims(const std::vector<std::string>& names, const verify::CheckedModel& model) {
  std::vector<int> out;
  if (names.empty()) {
    if (model.monitor_setup())
      for (int c = 0; c < verify::kClaimCount; ++c)
        if (imp::has_margin(c)) out.push_back(c);
    if (out.empty()) out.push_back(montecarlo::claim_index(model, "recovered"));
    return out;
  }
  for (const std::string& given : names) {
    const std::string n = canonical_claim(given);
    const int c = montecarlo::claim_index(model, n);
    if (c < 0)
      throw io::ConfigError("--claim", "unknown claim \"" + n + "\" for the " + model.claim_set_name() +
                                       " claim set; one of " + claim_list(model));
    if (std::find(out.begin(), out.end(), c) == out.end()) out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string pct(const nlohmann::json& v) {
  if (!v.is_number()) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f %%", 100.0 * v.get<double>());
  return b;
}

}  // namespace

void print_importance_report(std::ostream& os, const nlohmann::json& rep, const std::string& path) {
  os << "importance sampling (cross-entropy) of each claim's failure probability under the study's distribution\n"
     << "  seed " << rep["seed"].dump() << ", " << rep["search_space"]["dim"].dump() << " coordinates, "
     << rep["flights"].dump() << " flights; report " << path << "\n";
  TextTable t({"claim", "p", "CV", "95 % interval", "upper 95 % (exact)", "flights (adaptive + final)", "violations (final)",
               "flights for CV 10 %: IS", "uniform"});
  for (const auto& [name, c] : rep["claims"].items()) {
    const auto& e = c["failure_probability"];
    const auto& f = c["flights_for_cv"];
    t.add({name, number_cell(e["p"]), pct(e["cv"]),
           "[" + number_cell(e["interval_95"][0]) + ", " + number_cell(e["interval_95"][1]) + "]",
           number_cell(e["upper_95_exact"]),
           c["flights"]["adaptive"].dump() + " + " + c["flights"]["final"].dump(), e["hits"].dump(),
           number_cell(f["importance"]), number_cell(f["uniform"])});
  }
  t.print(os);
  for (const auto& [name, c] : rep["claims"].items()) {
    if (!c["reached_failure_level"].get<bool>() && !c["levels"].empty())
      os << "  note: " << name << ": the levels " << (c["stalled"].get<bool>() ? "stalled" : "ended") << " after "
         << c["levels"].size() << " with the level above 0 (gamma " << number_cell(c["levels"].back()["gamma"])
         << "): the final proposal is tilted towards low margins, not fitted to violations; the estimate is still "
            "unbiased (see its cv and ess)\n";
    // PSIS's thresholds (pareto_k.hpp): a tail of the weights too heavy for the sample variance to see.
    const auto& k = c["failure_probability"]["pareto_k"];
    if (k.is_number() && k.get<double>() >= montecarlo::kParetoKReliable)
      os << "  warning: " << name << ": Pareto k-hat of the weighted hits is " << number_cell(k) << " (>= "
         << montecarlo::kParetoKReliable << "): the weights are heavy-tailed, the standard error (so the CV, the "
            "95 % interval and the flights for CV 10 %) is unreliable; upper 95 % (exact) still holds\n";
    else if (k.is_number() && k.get<double>() >= montecarlo::kParetoKGood)
      os << "  note: " << name << ": Pareto k-hat of the weighted hits is " << number_cell(k) << " (in ["
         << montecarlo::kParetoKGood << ", " << montecarlo::kParetoKReliable << ")): the weights' variance may be "
            "infinite or barely finite and the standard error too small; compare another seed or upper 95 % (exact)\n";
    // (A generic claim is no part of a theorem: its violations are no counterexample.)
    if (c["violations_seen"]["final_inside"].get<int>() + c["violations_seen"]["adaptive_inside"].get<int>() > 0 &&
        c.value("part_of_statement", true))
      os << "  " << name << ": a flight INSIDE "
         << (c.contains("inside_means") ? c["inside_means"].get<std::string>().substr(7) : "Theorem 2's assumptions")
         << " violated the claim (see worst)\n";
  }
}

namespace {

}  // namespace

const char* ImportanceArgs::tuning_option_given() const {
  for (CLI::Option* o : {claim_opt, level_opt, budget_opt, rho_opt, defensive_opt, max_levels_opt})
    if (o && o->count() > 0) return o == claim_opt ? "--claim" : o == level_opt ? "--is-level-size"
                                                         : o == budget_opt ? "--is-budget"
                                                         : o == rho_opt ? "--is-rho"
                                                         : o == defensive_opt ? "--is-defensive"
                                                                              : "--is-max-levels";
  return nullptr;
}

bool ImportanceArgs::enabled() const {
  if (mode != "none" && mode != "ce")
    throw io::ConfigError("--importance", "must be none or ce (got \"" + mode + "\")");
  if (mode == "none")
    if (const char* t = tuning_option_given()) throw io::ConfigError(t, "needs --importance ce");
  return mode == "ce";
}

void add_importance_options(CLI::App& mcc, ImportanceArgs& a) {
  a.mode_opt = mcc.add_option("--importance", a.mode,
                              "none (default): the study above. ce: estimate each claim's failure\n"
                              "probability under the study's distribution by cross-entropy importance\n"
                              "sampling: adaptive levels (each the rho-quantile of the margins of\n"
                              "--is-level-size flights) tilt a proposal (a defensive mixture of the uniform\n"
                              "and a Beta per coordinate of the study's unit box) towards violations, then\n"
                              "--is-budget flights from the fixed proposal, weighted by 1/q, give p, its\n"
                              "standard error, CV, a 95 % interval and an exact upper bound. Report schema\n"
                              "quadsim.importance/1 (default -o importance.json); not with -n, --shard,\n"
                              "--resume or --until-bound. -s seeds it. Exit 3 when a flight inside the\n"
                              "assumptions violated a claim of the theorem's (or proposition's) statement\n"
                              "(a generic claim is no part of one). See docs/importance.md")
                   ->type_name("none|ce");
  a.claim_opt = mcc.add_option("--claim", a.claims,
                               "With --importance ce: a claim to estimate, repeatable: any claim of the\n"
                               "controller's claim set or a generic one (as falsify's --claim; its margin\n"
                               "steers the sampling). Default: ud_bounded_away_from_zero and\n"
                               "qtilde0_bounded_away_from_zero (short ud, q0) on kang, recovered on the others")
                    ->type_name("NAME");
  a.level_opt = mcc.add_option("--is-level-size", a.level_size, "Flights per adaptive level, in [10, 10000000] (default 1000)")
                    ->type_name("N");
  a.budget_opt = mcc.add_option("--is-budget", a.budget,
                                "Flights of the final (fixed-proposal) stage, in [2, 100000000] (default 2000);\n"
                                "the report counts the adaptive flights too")
                     ->type_name("N");
  a.rho_opt = mcc.add_option("--is-rho", a.rho, "Quantile of each adaptive level, in (0, 0.5] (default 0.1)")->type_name("R");
  a.defensive_opt = mcc.add_option("--is-defensive", a.defensive,
                                   "The uniform's share delta of the proposal, in (0, 1] (default 0.1): every\n"
                                   "weight is at most 1/delta")
                        ->type_name("D");
  a.max_levels_opt = mcc.add_option("--is-max-levels", a.max_levels, "Adaptive levels at most, in [0, 62] (default 10;\n"
                                                                     "0 = plain Monte-Carlo with --is-budget flights)")
                         ->type_name("L");
}

int run_importance(const ImportanceArgs& a, const ImportanceStudy& s) {
  imp::CeOptions o;
  auto model = make_model(s.config, s.source);
  const std::vector<int> claims = parse_claims(a.claims, *model);
  if (a.level_opt->count()) o.level_size = numeric_option("--is-level-size", a.level_size, 10, 10'000'000);
  if (a.budget_opt->count()) o.final_size = numeric_option("--is-budget", a.budget, 2, kMaxRuns);
  if (a.rho_opt->count()) o.rho = real_option("--is-rho", a.rho, 0.0, 0.5, "(0, 0.5]");
  if (a.defensive_opt->count()) o.defensive = real_option("--is-defensive", a.defensive, 0.0, 1.0, "(0, 1]");
  if (a.max_levels_opt->count()) o.max_levels = static_cast<int>(numeric_option("--is-max-levels", a.max_levels, 0, 62));
  o.seed = s.mc.seed;
  check_report_path(s.output);
  if (montecarlo::SearchSpace(s.mc.sampler).dim() < 1)
    throw io::ConfigError("--importance", "the study samples nothing (montecarlo.* fixes every quantity): there is "
                                          "no distribution to estimate a probability under").with_source(s.source);
  probe_writable(s.output);

  install_interrupt_handlers();
  o.stop = &stop_flag();
  const bool progress = !s.quiet && (s.progress || ::isatty(STDERR_FILENO));
  const unsigned threads = s.threads ? s.threads : montecarlo::default_thread_count();
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  nlohmann::json rep;
  try {
    rep = imp::importance_study({model, s.mc.sampler, threads, &stop_flag()}, s.resolved, claims, o,
                                progress ? std::function<void(const std::string&)>([](const std::string& line) {
                                  std::fprintf(stderr, "[importance] %s\n", line.c_str());
                                })
                                         : std::function<void(const std::string&)>());
  } catch (const imp::Interrupted&) {
    std::fprintf(stderr, "importance: interrupted; no report written (an importance estimate cannot be resumed)\n");
    return kExitInterrupted;
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep["timing"] = {{"wall_s", wall},
                   {"cpu_s", double(std::clock() - c0) / CLOCKS_PER_SEC},
                   {"threads", threads},
                   {"flights_per_s", wall > 0 ? rep["flights"].get<double>() / wall : 0.0}};
  if (!s.overrides.empty()) rep["overrides"] = s.overrides;
  if (!s.notes.empty()) rep["notes"] = s.notes;
  rep["provenance"] = provenance();  // left out of determinism comparisons, like timing
  io::write_json_atomic(s.output, rep);
  if (s.json) {
    if (!io::writes_to_stdout(s.output)) std::cout << rep.dump(2) << '\n';  // with -o -, once
  } else if (!s.quiet) {
    print_importance_report(table_stream(s.output), rep, s.output);  // on stderr when the report is on stdout
  }
  if (!s.quiet)
    std::fprintf(stderr, "%s: %s flights in %.1f s on %u threads\n", s.output.c_str(), rep["flights"].dump().c_str(), wall,
                 threads);
  return rep["violation_inside_found"].get<bool>() ? kExitNotOk : kExitOk;
}

}  // namespace quadsim::cli
