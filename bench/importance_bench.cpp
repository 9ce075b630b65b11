// quadsim_importance_bench — issue 17: the cross-entropy importance-sampling estimate of a claim's
// failure probability against brute-force plain Monte-Carlo, both on fast RK4 flights of the default
// study. Prints one JSON document on stdout (docs/performance.md "Rare-event estimates").
//
// Brute force: runs 0..N−1 of the study (montecarlo::fly_run, the path of `quadsim montecarlo`), k
// violations of N: p̂ = k/N, CV = √((1 − p̂)/k), the exact Clopper–Pearson interval, and the flights plain
// Monte-Carlo needs for CV 10 %, (1 − p)/(p·0.01). Importance sampling: importance::importance_study
// (what `quadsim montecarlo --importance ce` runs) for --repeat seeds, each with its flights and CV.
// Counts flights; timing is reported but nothing asserts on it. --violations FILE writes every
// violating brute-force run as {source, config, initial_state} (input of tools/add_counterexample.py).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/io/json_util.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/importance.hpp"
#include "quadsim/montecarlo/thread_pool.hpp"

using nlohmann::json;
using namespace quadsim;
namespace imp = quadsim::montecarlo::importance;

int main(int argc, char** argv) {
  CLI::App app{"Importance sampling (cross-entropy) against brute-force Monte-Carlo on RK4 flights of the default study"};
  std::uint64_t uniform_n = 200000, seed = 1;
  unsigned threads = 0;
  int repeat = 3;
  std::size_t level = 1000, final_n = 2000;
  std::string violations_path;
  imp::CeOptions defaults;
  double rho = defaults.rho, defensive = defaults.defensive;
  std::size_t min_elite = defaults.min_failure_elite;
  int refine = defaults.refine_levels;
  std::vector<std::string> claim_names = {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero"};
  app.add_option("--uniform", uniform_n, "Brute-force flights (runs 0..N-1 of the study, seed --seed)");
  app.add_option("--seed", seed, "Seed of the study (brute force) and of the first IS repeat");
  app.add_option("--repeat", repeat, "IS estimates, seeds seed..seed+repeat-1");
  app.add_option("--is-level-size", level, "IS flights per adaptive level");
  app.add_option("--is-budget", final_n, "IS flights of the final stage");
  app.add_option("--is-rho", rho, "CE quantile rho");
  app.add_option("--is-defensive", defensive, "CE defensive share delta");
  app.add_option("--is-min-failure-elite", min_elite, "CeOptions::min_failure_elite");
  app.add_option("--is-refine", refine, "CeOptions::refine_levels");
  app.add_option("--claim", claim_names, "Claims of the IS estimate");
  app.add_option("-j,--threads", threads, "Worker threads (default: the hardware's)");
  app.add_option("--violations", violations_path, "Write the violating brute-force runs here (JSON list)");
  CLI11_PARSE(app, argc, argv);
  if (!threads) threads = montecarlo::default_thread_count();

  json doc = json::parse(io::default_config_text());
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  const io::Config config = io::parse_config(doc, "<default study, rk4>");
  auto model = io::checked_model(config);
  montecarlo::MonteCarloConfig mc = io::parse_montecarlo(doc, config.simulation.divergence);
  mc.seed = seed;
  mc.n = uniform_n;
  json resolved = io::to_json(config);
  resolved.erase("initial_state");
  resolved["montecarlo"] = montecarlo::to_json(mc);
  const int claims[2] = {verify::kUdBounded, verify::kQtilde0Bounded};

  // Brute force: per run, whether each claim failed and whether the run was inside the assumptions.
  std::vector<unsigned char> fail(uniform_n * 2, 0), inside(uniform_n, 0), judged(uniform_n * 2, 0);
  std::vector<std::unique_ptr<verify::CheckedSimulator>> sims(threads);
  const auto t0 = std::chrono::steady_clock::now();
  montecarlo::parallel_for(uniform_n, threads, [&](std::size_t i, unsigned w) {
    if (!sims[w]) sims[w] = std::make_unique<verify::CheckedSimulator>(model);
    const montecarlo::RunRecord r = montecarlo::fly_run(*sims[w], mc, i);
    for (int c = 0; c < 2; ++c) {
      fail[i * 2 + c] = r.claim[claims[c]] == verify::Outcome::Fails;
      judged[i * 2 + c] = r.claim[claims[c]] != verify::Outcome::NotJudged;
    }
    inside[i] = r.inside();
  });
  const double uniform_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  json out = {{"config", "configs/montecarlo_default.json with simulation.integrator = {type: rk4, substeps: 1}"},
              {"threads", threads}};
  json uni = {{"flights", uniform_n}, {"seed", seed}, {"wall_s", uniform_wall}};
  json viol = json::array();
  for (int c = 0; c < 2; ++c) {
    std::uint64_t k = 0, k_in = 0, nj = 0;
    json idx = json::array();
    for (std::uint64_t i = 0; i < uniform_n; ++i) {
      nj += !judged[i * 2 + c];
      if (!fail[i * 2 + c]) continue;
      ++k;
      k_in += inside[i];
      idx.push_back(i);
    }
    const imp::Estimate e = imp::binomial_estimate(k, uniform_n);
    uni[verify::kClaimNames[claims[c]]] = {{"violations", k}, {"violations_inside", k_in}, {"not_judged", nj},
                                           {"p", e.p}, {"cv", io::finite_or_null(e.cv)},
                                           {"interval_95_clopper_pearson", {e.lo95, e.hi95}},
                                           {"flights_for_cv_10pct", io::finite_or_null(std::ceil(imp::uniform_flights_for_cv(e.p, 0.1)))},
                                           {"indices", idx}};
  }
  for (std::uint64_t i = 0; i < uniform_n; ++i) {
    if (!fail[i * 2] && !fail[i * 2 + 1]) continue;
    const sim::InitialStateConfig s = montecarlo::initial_state_of(mc, i);
    viol.push_back({{"source", "montecarlo default study (rk4) seed " + std::to_string(seed) + " run " + std::to_string(i)},
                    {"config", resolved},
                    {"initial_state",
                     {{"position", io::json_array(s.position_W)},
                      {"velocity", io::json_array(s.velocity_W)},
                      {"body_rate", io::json_array(s.body_rate_B)},
                      {"attitude", {{"quaternion", {s.attitude_WB.w(), s.attitude_WB.x(), s.attitude_WB.y(), s.attitude_WB.z()}}}}}}});
  }
  out["uniform"] = uni;

  // Importance sampling, --repeat seeds.
  json is = json::array();
  for (int r = 0; r < repeat; ++r) {
    imp::CeOptions o;
    o.level_size = level;
    o.final_size = final_n;
    o.seed = seed + static_cast<std::uint64_t>(r);
    o.rho = rho;
    o.defensive = defensive;
    o.min_failure_elite = min_elite;
    o.refine_levels = refine;
    std::vector<int> is_claims;
    for (const auto& n : claim_names)
      for (int c = 0; c < 2; ++c)
        if (n == verify::kClaimNames[claims[c]]) is_claims.push_back(claims[c]);
    const auto t1 = std::chrono::steady_clock::now();
    json rep = imp::importance_study({model, mc.sampler, threads, nullptr}, resolved,
                                     is_claims, o);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    json row = {{"seed", o.seed}, {"wall_s", wall}};
    for (int c = 0; c < 2; ++c) {
      if (!rep["claims"].contains(verify::kClaimNames[claims[c]])) continue;
      const json& cl = rep["claims"][verify::kClaimNames[claims[c]]];
      row[verify::kClaimNames[claims[c]]] = {{"p", cl["failure_probability"]["p"]},
                                             {"cv", cl["failure_probability"]["cv"]},
                                             {"interval_95", cl["failure_probability"]["interval_95"]},
                                             {"hits", cl["failure_probability"]["hits"]},
                                             {"flights", cl["flights"]["total"]},
                                             {"levels", cl["levels"].size()},
                                             {"reached_failure_level", cl["reached_failure_level"]},
                                             {"flights_for_cv_10pct", cl["flights_for_cv"]["importance"]},
                                             {"proposal", cl["proposal"]}};
    }
    is.push_back(row);
  }
  out["importance"] = {{"level_size", level}, {"final_size", final_n}, {"rho", rho}, {"defensive", defensive},
                       {"min_failure_elite", min_elite}, {"refine_levels", refine}, {"runs", is}};
  if (!violations_path.empty()) std::ofstream(violations_path) << viol.dump(1) << '\n';
  std::cout << out.dump(2) << '\n';
  return 0;
}
