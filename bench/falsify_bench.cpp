// quadsim_falsify_bench — falsification benchmark of issue 17 (a benchmark, never a timed test).
//
// On the embedded default study's space (configs/montecarlo_default.json), for each claim and method,
// runs the search for seeds 1..S with a budget of flights and reports ARCH-COMP style: seeds, successes
// (a violation found within the budget), and min / median / max flights to the first violation over the
// successes. Then the --inside-only study: per seed, the lowest min ‖u_d‖ of a flight inside Theorem 2's
// assumptions found within the budget, and how many seeds beat a reference value (0.296 m/s², the
// worst inside the assumptions in the uniform 10 000-run study).
// Flight counts do not depend on the machine or the thread count; the wall times printed do.
//
//   quadsim_falsify_bench [--seeds 10] [--budget 500] [--inside-budget 1500] [--methods default,default:2,uniform,...]
//                         [--inside-methods default,uniform] [--claims ud_bounded_away_from_zero,...] [-j T]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/montecarlo/batch.hpp"
#include "quadsim/montecarlo/falsify.hpp"
#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/sim/simulation.hpp"

namespace {

using namespace quadsim;
using nlohmann::json;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string cell(double x) {
  if (!std::isfinite(x)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, x == std::floor(x) ? "%.0f" : "%.1f", x);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"quadsim_falsify_bench: flights to the first violation, per method and claim (issue 17)"};
  int seeds = 10;
  std::uint64_t budget = 500, inside_budget = 1500;
  std::string methods = "default,uniform,halton,nelder-mead", inside_methods = "default,uniform,nelder-mead";
  std::string claims = "ud_bounded_away_from_zero,qtilde0_bounded_away_from_zero";
  unsigned threads = 0;
  double inside_reference = 0.296;
  std::size_t start_points = 0;
  double local_step = 0;
  app.add_option("--seeds", seeds, "seeds 1..S per method and claim")->check(CLI::PositiveNumber);
  app.add_option("--budget", budget, "flights per search (violation study)")->check(CLI::PositiveNumber);
  app.add_option("--inside-budget", inside_budget, "flights per search (--inside-only study; 0: skip it)");
  app.add_option("--methods", methods, "methods of the violation study, comma-separated");
  app.add_option("--inside-methods", inside_methods, "methods of the --inside-only study (empty: skip it)");
  app.add_option("--claims", claims, "claims of the violation study, comma-separated");
  app.add_option("--inside-reference", inside_reference, "min |u_d| to beat inside the assumptions [m/s^2]");
  app.add_option("--start-points", start_points, "default method: size of the Halton start (0: its own)");
  app.add_option("--local-step", local_step, "default method: Subplex's initial step (0: its own)");
  app.add_option("-j,--threads", threads, "worker threads (0: the cores); counts do not depend on it");
  CLI11_PARSE(app, argc, argv);

  const json doc = io::parse_json_text(io::default_config_text());
  io::Config config = io::parse_config(doc, "<embedded default>");
  const montecarlo::MonteCarloConfig mc = io::parse_montecarlo(doc, config.simulation.divergence);
  auto model = std::make_shared<const verify::CheckedModel>(config, config.checks);
  json out = {{"schema", "quadsim.falsify_bench/1"}, {"seeds", seeds}, {"budget", budget}, {"violation_study", json::array()}};

  // A method is a --method name, or "default:K" for the default with K Subplex runs in lockstep.
  const auto parse_method = [](const std::string& m) -> std::optional<std::pair<montecarlo::SearchMethod, std::size_t>> {
    const std::size_t colon = m.find(':');
    const auto method = montecarlo::search_method_from(m.substr(0, colon));
    if (!method) return std::nullopt;
    if (colon == std::string::npos) return std::make_pair(*method, std::size_t{1});
    if (*method != montecarlo::SearchMethod::Default) return std::nullopt;
    const std::size_t k = std::strtoul(m.c_str() + colon + 1, nullptr, 10);
    if (k < 1 || k > montecarlo::kMaxParallelStarts) return std::nullopt;
    return std::make_pair(*method, k);
  };
  const auto run_one = [&](const std::string& method, int claim, bool inside_only, std::uint64_t seed, std::uint64_t b,
                           montecarlo::FalsifyEvaluator& ev) {
    montecarlo::SearchOptions o;
    o.method = parse_method(method)->first;
    o.parallel_starts = parse_method(method)->second;
    o.budget = b;
    o.seed = seed;
    o.stop_at_violation = !inside_only;
    o.start_points = start_points;
    o.local_step = local_step;
    (void)claim;
    return montecarlo::search(ev.space().dim(), ev.evaluator(), o);
  };

  std::printf("Violation study: %d seeds, budget %llu flights, default study's space (dim 12)\n\n", seeds,
              static_cast<unsigned long long>(budget));
  std::printf("| claim | method | seeds | successes | min | median | max | median batches | flights flown | wall [s] |\n"
              "|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& cname : split(claims)) {
    const int claim = montecarlo::claim_index(cname);
    if (claim < 0) {
      std::fprintf(stderr, "unknown claim %s\n", cname.c_str());
      return 2;
    }
    for (const std::string& m : split(methods)) {
      if (!parse_method(m)) {
        std::fprintf(stderr, "unknown method %s\n", m.c_str());
        return 2;
      }
      std::vector<double> hits, batches;
      json per_seed = json::array();
      std::uint64_t flown = 0;
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 1; s <= seeds; ++s) {
        montecarlo::FalsifyEvaluator ev(model, mc.sampler, claim, false, threads);
        const montecarlo::SearchResult r = run_one(m, claim, false, s, budget, ev);
        flown += r.submitted;
        if (r.first_violation) {
          hits.push_back(static_cast<double>(*r.first_violation));
          batches.push_back(static_cast<double>(r.first_violation_batch));
          // The flight the search calls a violation is one the monitor judged `fails`, status as flown.
          const montecarlo::FalsifyFlight& f = ev.flights().at(*r.first_violation - 1);
          if (!f.violated()) {
            std::fprintf(stderr, "BUG: seed %d: violation without a failing verdict\n", s);
            return 1;
          }
        }
        per_seed.push_back({{"seed", s},
                            {"flights_to_first_violation", r.first_violation ? json(*r.first_violation) : json(nullptr)},
                            {"batches_to_first_violation", r.first_violation ? json(r.first_violation_batch) : json(nullptr)},
                            {"best_margin", std::isfinite(r.best_objective) ? json(r.best_objective) : json(nullptr)}});
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double mn = hits.empty() ? NAN : *std::min_element(hits.begin(), hits.end());
      const double mx = hits.empty() ? NAN : *std::max_element(hits.begin(), hits.end());
      std::printf("| %s | %s | %d | %zu | %s | %s | %s | %s | %llu | %.0f |\n", cname.c_str(), m.c_str(), seeds, hits.size(),
                  cell(mn).c_str(), cell(median_of(hits)).c_str(), cell(mx).c_str(), cell(median_of(batches)).c_str(),
                  static_cast<unsigned long long>(flown), wall);
      std::fflush(stdout);
      out["violation_study"].push_back({{"claim", cname},
                                        {"method", m},
                                        {"successes", hits.size()},
                                        {"min", hits.empty() ? json(nullptr) : json(mn)},
                                        {"median", hits.empty() ? json(nullptr) : json(median_of(hits))},
                                        {"max", hits.empty() ? json(nullptr) : json(mx)},
                                        {"median_batches", batches.empty() ? json(nullptr) : json(median_of(batches))},
                                        {"per_seed", per_seed}});
    }
  }

  if (inside_budget > 0 && !split(inside_methods).empty()) {
    std::printf("\n--inside-only study (ud_bounded_away_from_zero): %d seeds, budget %llu flights; lowest min |u_d| of a "
                "flight inside Theorem 2's assumptions, against %.3f m/s^2\n\n",
                seeds, static_cast<unsigned long long>(inside_budget), inside_reference);
    std::printf("| method | seeds | seeds below %.3f | min | median | max [m/s^2] | counterexamples | wall [s] |\n|---|---|---|---|---|---|---|---|\n",
                inside_reference);
    out["inside_study"] = json::array();
    const int claim = montecarlo::claim_index("ud_bounded_away_from_zero");
    for (const std::string& m : split(inside_methods)) {
      if (!parse_method(m)) {
        std::fprintf(stderr, "unknown method %s\n", m.c_str());
        return 2;
      }
      std::vector<double> worst;
      int below = 0, counterexamples = 0;
      json per_seed = json::array();
      const auto t0 = std::chrono::steady_clock::now();
      for (int s = 1; s <= seeds; ++s) {
        montecarlo::FalsifyEvaluator ev(model, mc.sampler, claim, true, threads);
        const montecarlo::SearchResult r = run_one(m, claim, true, s, inside_budget, ev);
        double ud = std::nan("");
        if (r.best_evaluation) {
          const montecarlo::FalsifyFlight& f = ev.flights().at(r.best_evaluation - 1);
          ud = f.verdict.value;
          if (!f.inside()) {
            std::fprintf(stderr, "BUG: seed %d: the best inside flight is not inside\n", s);
            return 1;
          }
          counterexamples += f.violated();
        }
        worst.push_back(ud);
        below += ud < inside_reference;
        per_seed.push_back({{"seed", s}, {"min_ud_norm_inside", std::isfinite(ud) ? json(ud) : json(nullptr)},
                            {"best_evaluation", r.best_evaluation}});
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("| %s | %d | %d | %.3f | %.3f | %.3f | %d | %.0f |\n", m.c_str(), seeds, below,
                  *std::min_element(worst.begin(), worst.end()), median_of(worst),
                  *std::max_element(worst.begin(), worst.end()), counterexamples, wall);
      std::fflush(stdout);
      out["inside_study"].push_back({{"method", m}, {"below_reference", below}, {"counterexamples", counterexamples},
                                     {"per_seed", per_seed}});
    }
  }
  std::cerr << out.dump() << '\n';
  return 0;
}
