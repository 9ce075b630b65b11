// `quadsim sweep`: the same Monte-Carlo study at every point of a grid over one or two config keys, with
// common random numbers (the same seed, hence the same sampled starts and, per run index, the same wind,
// sensor and model-error realisations at every point), one report and one table. docs/sweep.md.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "common.hpp"
#include "provenance.hpp"
#include "study_point.hpp"
#include "quadsim/io/output.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

struct SweepArgs {
  std::string config, output = "sweep.json", n, seed, threads;
  std::vector<std::string> vary;
  bool n_given = false, seed_given = false, threads_given = false, quiet = false, json = false;
};

/// One swept key and its values (each a JSON value, as --set would give it).
struct Axis {
  std::string key;
  std::vector<nlohmann::json> values;
};

/// KEY=lin:a:b:k, KEY=log:a:b:k (a, b > 0) or KEY=[v1, v2, ...] (JSON values).
Axis parse_axis(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw io::ConfigError("--vary", "must be KEY=SPEC, SPEC lin:a:b:k, log:a:b:k or a JSON list (got \"" + text + "\")");
  Axis a{text.substr(0, eq), {}};
  const std::string spec = text.substr(eq + 1);
  if (spec.rfind("lin:", 0) == 0 || spec.rfind("log:", 0) == 0) {
    std::vector<std::string> f;
    std::stringstream ss(spec.substr(4));
    for (std::string part; std::getline(ss, part, ':');) f.push_back(part);
    if (f.size() != 3) throw io::ConfigError("--vary", "\"" + text + "\": " + spec.substr(0, 3) + " needs a:b:k");
    const double lo = finite_number(f[0], "--vary", text), hi = finite_number(f[1], "--vary", text);
    const std::optional<std::uint64_t> k = decimal(f[2]);
    if (!k || *k < 1 || *k > 1000) throw io::ConfigError("--vary", "\"" + text + "\": k must be a decimal integer in [1, 1000]");
    const bool log = spec[1] == 'o';
    if (log && !(lo > 0 && hi > 0)) throw io::ConfigError("--vary", "\"" + text + "\": log: needs a > 0 and b > 0");
    for (std::uint64_t i = 0; i < *k; ++i) {
      const double u = *k == 1 ? 0.0 : double(i) / double(*k - 1);
      a.values.emplace_back(log ? std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))) : lo + u * (hi - lo));
    }
    return a;
  }
  nlohmann::json list;
  try {
    list = io::parse_json_text(spec);
  } catch (const io::ConfigError&) {
    list = nullptr;
  }
  if (!list.is_array() || list.empty())
    throw io::ConfigError("--vary", "\"" + text + "\": SPEC must be lin:a:b:k, log:a:b:k or a non-empty JSON list");
  for (const auto& v : list) a.values.push_back(v);
  return a;
}

/// The assignments of one grid point, as --set would give them.
std::vector<std::string> point_assignments(const std::vector<Axis>& axes, const std::vector<std::size_t>& at) {
  std::vector<std::string> out;
  for (std::size_t d = 0; d < axes.size(); ++d) out.push_back(axes[d].key + "=" + axes[d].values[at[d]].dump());
  return out;
}

std::string point_name(const std::vector<std::string>& assignments) {
  std::string where;
  for (const std::string& a : assignments) where += (where.empty() ? "" : ", ") + a;
  return where;
}

/// What a sweep keeps of one point's Monte-Carlo report (its per-run table is left out: replay a point
/// with `quadsim montecarlo` and the point's --set assignments).
nlohmann::json point_summary(const nlohmann::json& rep) {
  nlohmann::json p;
  for (const char* k : {"n", "finished", "complete", "verdict", "inside_assumptions", "failures", "claims", "generic_claims"})
    if (rep.contains(k)) p[k] = rep[k];
  return p;
}

/// The Monte-Carlo report of one point.
nlohmann::json fly_point(const StudyPoint& point, unsigned threads) {
  montecarlo::BatchOptions opt;
  opt.threads = threads;
  opt.progress = false;
  opt.stop = &stop_flag();
  const montecarlo::BatchResult b = montecarlo::run_batch(point.model, point.mc, opt);
  return montecarlo::build_report(*point.model, point.resolved, point.mc, b.records, b.complete, 0, 1, {{"wall_s", b.wall_s}});
}

std::string cell_fraction(const nlohmann::json& c, const char* k, const char* interval) {
  if (!c.contains(k) || !c[k].is_number()) return "-";
  char b[64];
  const auto& i = c["interval_95"][interval];
  std::snprintf(b, sizeof b, "%.3g [%.3g, %.3g]", c[k].get<double>(), i[0].get<double>(), i[1].get<double>());
  return b;
}

void print_sweep(std::ostream& os, const nlohmann::json& rep) {
  std::vector<std::string> head;
  for (const auto& ax : rep["axes"]) head.push_back(ax["key"]);
  for (const char* h : {"verdict", "inside", "ok", "diverged", "crashed", "verdict claims failing inside", "recovered [95 %]",
                        "tracking [95 %]"})
    head.push_back(h);
  TextTable t(head);
  for (const auto& p : rep["points"]) {
    std::vector<std::string> row;
    for (const auto& v : p["values"]) row.push_back(v.is_number() ? number_cell(v) : v.dump());
    const auto& r = p["report"];
    row.push_back(r["verdict"].value("status", "-"));
    row.push_back(r.contains("inside_assumptions") ? r["inside_assumptions"].value("count", nlohmann::json()).dump() : "-");
    for (const char* s : {"ok", "diverged", "crashed"})
      row.push_back(r["failures"].contains(s) ? r["failures"][s].dump() : "-");
    // The claims of the verdict (a Kang study's Theorem 2 claims; every claim of the set otherwise).
    const nlohmann::json verdict_claims = r["verdict"].value("theorem2_claims", nlohmann::json::array());
    std::string failing;
    for (const auto& [name, c] : r["claims"].items()) {
      const bool in_verdict = verdict_claims.empty() ||
                              std::find(verdict_claims.begin(), verdict_claims.end(), nlohmann::json(name)) != verdict_claims.end();
      if (in_verdict && c.is_object() && c.value("fails_inside", 0) > 0)
        failing += (failing.empty() ? "" : ", ") + name + " " + std::to_string(c.value("fails_inside", 0));
    }
    row.push_back(failing.empty() ? "none" : failing);
    const auto& g = r["generic_claims"]["claims"];
    row.push_back(cell_fraction(g["recovered"], "fraction", "fraction"));
    row.push_back(cell_fraction(g["tracking_error_bounded"], "fraction", "fraction"));
    t.add(row);
  }
  t.print(os);
}

int cmd_sweep(const SweepArgs& a) {
  if (a.vary.empty() || a.vary.size() > 2) throw io::ConfigError("--vary", "give one or two --vary KEY=SPEC");
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  std::vector<Axis> axes;
  for (const std::string& v : a.vary) axes.push_back(parse_axis(v));
  if (axes.size() == 2 && axes[0].key == axes[1].key) throw io::ConfigError("--vary", "the two keys are the same");
  check_report_path(a.output);
  const nlohmann::json base =
      search_base_document(a.config, a.n_given ? &a.n : nullptr, a.seed_given ? &a.seed : nullptr);
  const std::string source = a.config.empty() ? "<embedded default>" : a.config;
  // Every point is validated before the first flight: a bad value is refused naming its point.
  std::vector<std::vector<std::size_t>> grid;
  for (std::size_t i = 0; i < axes[0].values.size(); ++i)
    for (std::size_t j = 0; j < (axes.size() > 1 ? axes[1].values.size() : 1); ++j)
      grid.push_back(axes.size() > 1 ? std::vector<std::size_t>{i, j} : std::vector<std::size_t>{i});
  for (const auto& at : grid) {
    const std::vector<std::string> as = point_assignments(axes, at);
    (void)prepare_point(point_document(base, as), source, "--vary", point_name(as));
  }
  probe_writable(a.output);
  install_interrupt_handlers();
  nlohmann::json rep;
  rep["schema"] = "quadsim.sweep/1";
  rep["source"] = source;
  nlohmann::json ax = nlohmann::json::array();
  for (const Axis& x : axes) ax.push_back({{"key", x.key}, {"values", x.values}});
  rep["axes"] = ax;
  rep["common_random_numbers"] = "every point flies the same montecarlo.seed and environment.seed: run i has the same "
                                 "start and the same world realisation at every point";
  rep["points"] = nlohmann::json::array();
  bool complete = true;
  for (std::size_t p = 0; p < grid.size() && complete; ++p) {
    const std::vector<std::string> as = point_assignments(axes, grid[p]);
    const nlohmann::json r = fly_point(prepare_point(point_document(base, as), source, "--vary", point_name(as)), threads);
    complete = r.value("complete", false);
    nlohmann::json values = nlohmann::json::array();
    for (std::size_t d = 0; d < axes.size(); ++d) values.push_back(axes[d].values[grid[p][d]]);
    rep["points"].push_back({{"values", values}, {"config_hash", r.value("config_hash", "")}, {"report", point_summary(r)}});
    if (!a.quiet) std::fprintf(stderr, "[sweep] point %zu/%zu done\n", p + 1, grid.size());
  }
  rep["complete"] = complete && rep["points"].size() == grid.size();
  if (!overrides().empty()) rep["overrides"] = overrides();
  rep["provenance"] = provenance();
  io::write_json_atomic(a.output, rep);
  if (a.json) {
    if (!io::writes_to_stdout(a.output)) std::cout << rep.dump(2) << '\n';
  } else if (!a.quiet) {
    print_sweep(table_stream(a.output), rep);
  }
  return rep["complete"].get<bool>() ? kExitOk : kExitInterrupted;
}

}  // namespace

Command add_sweep(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* sw = app.add_subcommand(
      "sweep", "The same Monte-Carlo study at every point of a grid over one or two config keys, with common\n"
               "random numbers (the same starts and world realisations at every point, so differences between\n"
               "points are the parameter's, not the sampler's); per point the verdict, the runs inside, the\n"
               "statuses, the claims failing inside and the generic claims with exact 95 % intervals. SPEC:\n"
               "lin:a:b:k (k values from a to b), log:a:b:k (geometric), or a JSON list. Deterministic. Exit 0,\n"
               "2 for a bad option or a point that is not a valid config (refused before flying), 130 interrupted.\n"
               "Example: quadsim sweep --vary controller.rate_hz=[50,100,200,400] -n 200 -o out/sweep_rate.json");
  sw->add_option("config", a->config, "Flight configuration (file or shipped NAME; default: the default study)")->type_name("CONFIG");
  sw->add_option("-c,--config", a->config, "The same as CONFIG (as montecarlo spells it)")->type_name("CONFIG");
  sw->add_option("--vary", a->vary, "KEY=SPEC, once or twice (a 1-D or 2-D grid)")->type_name("KEY=SPEC");
  CLI::Option* n_opt = sw->add_option("-n,--n", a->n, "Runs per point (default: montecarlo.n)")->type_name("N");
  CLI::Option* seed_opt = sw->add_option("-s,--seed", a->seed, "Seed of every point's sampler")->type_name("SEED");
  CLI::Option* threads_opt = sw->add_option("-j,--threads", a->threads, "Worker threads; the report does not depend on it")
                                 ->type_name("THREADS");
  sw->add_option("-o,--output", a->output, "Report file (written atomically; - = stdout)")->type_name("FILE")->capture_default_str();
  add_set_option(*sw);
  sw->add_flag("-q,--quiet", a->quiet, "No progress and no table");
  sw->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {sw, [a, n_opt, seed_opt, threads_opt] {
            a->n_given = n_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            return cmd_sweep(*a);
          }};
}

}  // namespace quadsim::cli
