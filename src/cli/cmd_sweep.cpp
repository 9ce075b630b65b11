// `quadsim sweep`: the same Monte-Carlo study at every point of a grid over one or two config keys, with
// common random numbers (the same seed, hence the same sampled starts and, per run index, the same wind,
// sensor and model-error realisations at every point), one report and one table. docs/sweep.md.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "common.hpp"
#include "provenance.hpp"
#include "study_point.hpp"
#include "sweep_report.hpp"
#include "quadsim/io/output.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

struct SweepArgs {
  std::string config, output = "sweep.json", n, seed, threads, shard, resume;
  std::vector<std::string> vary;
  std::string preset;  ///< "region" for `quadsim region`
  bool n_given = false, seed_given = false, threads_given = false, quiet = false, json = false, shard_given = false,
       resume_given = false;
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
      // The ends exactly as written (exp(log(b)) can miss b by an ulp, past a limit the config enforces).
      const double v = i == 0 ? lo : i + 1 == *k ? hi : log ? std::exp(std::log(lo) + u * (std::log(hi) - std::log(lo))) : lo + u * (hi - lo);
      a.values.emplace_back(v);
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

/// The start keys, which are not config keys: each sets the sampler so that one quantity of the start is
/// fixed and the rest stays random (docs/region.md).
///   start.tilt_deg = θ   the tilt exactly θ (montecarlo.attitude tilt_limited, min = max = θ), heading uniform
///   start.body_rate = w  ‖ω(0)‖ exactly w (the shell body_rate_min_radius = body_rate_radius = w)
///   start.speed = v      ‖v(0)‖ exactly v (velocity_min_radius = velocity_radius = v)
void add_assignments(const std::string& key, const nlohmann::json& v, std::vector<std::string>& out) {
  const std::string x = v.dump();
  if (key == "start.tilt_deg") {
    out.push_back("montecarlo.attitude={\"distribution\":\"tilt_limited\",\"min_tilt_deg\":" + x + ",\"max_tilt_deg\":" + x + "}");
  } else if (key == "start.body_rate") {
    out.push_back("montecarlo.body_rate_radius=" + x);
    out.push_back("montecarlo.body_rate_min_radius=" + x);
  } else if (key == "start.speed") {
    out.push_back("montecarlo.velocity_radius=" + x);
    out.push_back("montecarlo.velocity_min_radius=" + x);
  } else {
    out.push_back(key + "=" + x);
  }
}

/// The assignments of one grid point, as --set would give them.
std::vector<std::string> point_assignments(const std::vector<Axis>& axes, const std::vector<std::size_t>& at) {
  std::vector<std::string> out;
  for (std::size_t d = 0; d < axes.size(); ++d) add_assignments(axes[d].key, axes[d].values[at[d]], out);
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
  // The worst run of each failing claim, by index: replay it with the point's montecarlo command, then
  // `quadsim run --replay POINT.json --index I`.
  nlohmann::json worst = nlohmann::json::object();
  if (rep.contains("worst_runs"))
    for (const auto& [claim, list] : rep["worst_runs"].items())
      if (list.is_array() && !list.empty() && list[0].contains("index") && list[0].contains("holds") &&
          list[0]["holds"] == false)
        worst[claim] = list[0]["index"];
  p["worst_runs"] = worst;
  if (rep.contains("starts")) p["starts"] = rep["starts"];
  if (rep.contains("certificate") && rep["certificate"].is_object() && rep["certificate"].contains("gain_condition")) {
    const auto& c = rep["certificate"];
    p["certificate"] = {{"gain_condition", c["gain_condition"].value("holds", false)},
                        {"gain_ratio", c["gain_condition"].value("ratio", nlohmann::json())},
                        {"gamma", c.value("gamma", nlohmann::json())}};
  }
  return p;
}

/// The command that flies one point's study on its own (its per-run table, for replaying its worst runs).
std::string point_replay(const SweepArgs& a, const nlohmann::json& base, const std::vector<std::string>& assignments) {
  std::string cmd = "quadsim montecarlo";
  if (!a.config.empty()) cmd += " -c " + shell_word(a.config);
  for (const std::string& o : overrides()) cmd += " --set " + shell_word(o);
  for (const std::string& as : assignments) cmd += " --set " + shell_word(as);
  const nlohmann::json& mc = base.contains("montecarlo") ? base["montecarlo"] : nlohmann::json::object();
  if (mc.contains("n")) cmd += " -n " + mc["n"].dump();
  if (mc.contains("seed")) cmd += " -s " + mc["seed"].dump();
  return cmd + " -o sweep_point.json";
}

/// The points a partial report (--resume) has finished, by grid index, after checking it is this sweep's.
std::map<std::size_t, nlohmann::json> finished_points(const std::string& path, const nlohmann::json& axes) {
  const nlohmann::json prev = read_json_file(path);
  if (prev.value("schema", "") != "quadsim.sweep/1")
    throw io::ConfigError("--resume", path + " is not a quadsim.sweep/1 report");
  if (prev["axes"] != axes) throw io::ConfigError("--resume", path + " sweeps other keys or values than --vary gives");
  std::map<std::size_t, nlohmann::json> done;
  for (const auto& p : prev["points"])
    if (p.contains("index") && p["report"].value("complete", false)) done[p["index"].get<std::size_t>()] = p;
  return done;
}

/// What the region pictures need of a point's runs: how many hold every claim of the statement and how many
/// fail one (a claim may also be not judged, e.g. no decay to fit from a start at rest), how many
/// are inside the assumptions of every claim of the statement (certified) and of those how many hold, and the median certified bound on
/// ‖ω̃(0)‖ against the median ‖ω̃(0)‖ (Kang; zero elsewhere).
nlohmann::json starts_summary(const std::vector<montecarlo::RunRecord>& records) {
  std::size_t n = 0, hold = 0, fails = 0, inside = 0, inside_hold = 0, recovered = 0;
  std::vector<double> bound, omega;
  for (const auto& r : records) {
    if (!r.done) continue;
    ++n;
    // Inside: every claim of the statement inside its own assumptions (Kang: the run's, for every claim;
    // Lee: each proposition's, e.g. Psi(0) < psi_bar).
    bool in = r.theorem_mask != 0;
    for (int c = 0; c < r.claim_count; ++c)
      if (r.theorem_mask >> c & 1u) in = in && r.claim_assumptions[c] == verify::Tristate::True;
    hold += r.theorem2_claims();
    fails += r.theorem2_fails();
    inside += in;
    inside_hold += in && r.theorem2_claims();
    recovered += r.generic[0] == verify::Outcome::Holds;
    if (std::isfinite(r.omega_tilde0_bound)) bound.push_back(r.omega_tilde0_bound);
    if (std::isfinite(r.omega_tilde0)) omega.push_back(r.omega_tilde0);
  }
  return {{"runs", n},
          {"statement_holds", hold},
          {"statement_fails", fails},
          {"inside", inside},
          {"inside_and_statement_holds", inside_hold},
          {"recovered", recovered},
          {"omega_tilde0_bound", montecarlo::distribution(bound)},
          {"omega_tilde0", montecarlo::distribution(omega)}};
}

/// The Monte-Carlo report of one point, with its starts summary and (Kang) the certificate's verdict.
nlohmann::json fly_point(const StudyPoint& point, unsigned threads) {
  montecarlo::BatchOptions opt;
  opt.threads = threads;
  opt.progress = false;
  opt.stop = &stop_flag();
  const montecarlo::BatchResult b = montecarlo::run_batch(point.model, point.mc, opt);
  nlohmann::json rep =
      montecarlo::build_report(*point.model, point.resolved, point.mc, b.records, b.complete, 0, 1, {{"wall_s", b.wall_s}});
  rep["starts"] = starts_summary(b.records);
  return rep;
}

std::string cell_fraction(const nlohmann::json& c, const char* k, const char* interval) {
  if (!c.contains(k) || !c[k].is_number()) return "-";
  char b[64];
  const auto& i = c["interval_95"][interval];
  std::snprintf(b, sizeof b, "%.3g [%.3g, %.3g]", c[k].get<double>(), i[0].get<double>(), i[1].get<double>());
  return b;
}


}  // namespace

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


nlohmann::json merge_sweep_reports(const std::vector<nlohmann::json>& shards) {
  if (shards.empty()) throw std::runtime_error("merge: no sweep report given");
  const nlohmann::json& first = shards.front();
  const nlohmann::json shard0 = first.value("shard", nlohmann::json{{"count", 1}});
  std::map<std::size_t, nlohmann::json> points;
  std::size_t total = 0;
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const nlohmann::json& s = shards[i];
    const std::string which = "report " + std::to_string(i + 1);
    if (s.value("schema", "") != "quadsim.sweep/1") throw std::runtime_error("merge: " + which + " is not a sweep report");
    if (s["axes"] != first["axes"]) throw std::runtime_error("merge: " + which + " sweeps other keys or values");
    if (s.value("source", "") != first.value("source", "")) throw std::runtime_error("merge: " + which + " has another config");
    const nlohmann::json sh = s.value("shard", nlohmann::json{{"count", 1}});
    if (sh["count"] != shard0["count"]) throw std::runtime_error("merge: " + which + " is a shard of another split");
    std::size_t grid = 1;
    for (const auto& ax : s["axes"]) grid *= ax["values"].size();
    total = grid;
    for (const auto& p : s["points"]) {
      const std::size_t k = p.at("index").get<std::size_t>();
      if (points.count(k)) throw std::runtime_error("merge: point " + std::to_string(k) + " is given twice");
      points[k] = p;
    }
  }
  nlohmann::json rep = first;
  rep.erase("shard");
  rep.erase("provenance");
  rep["points"] = nlohmann::json::array();
  bool complete = true;
  nlohmann::json missing = nlohmann::json::array();
  for (std::size_t k = 0; k < total; ++k) {
    const auto it = points.find(k);
    if (it == points.end()) {
      missing.push_back(k);
      complete = false;
      continue;
    }
    complete = complete && it->second["report"].value("complete", false);
    rep["points"].push_back(it->second);
  }
  rep["complete"] = complete;
  if (!missing.empty()) rep["missing_points"] = missing;
  return rep;
}

namespace {
std::string csv_number(const nlohmann::json& v) { return v.is_number() ? v.dump() : ""; }
}  // namespace

void write_sweep_csv(std::ostream& os, const nlohmann::json& rep) {
  std::vector<std::string> claims;
  if (!rep["points"].empty())
    for (const auto& [name, c] : rep["points"][0]["report"]["claims"].items())
      if (c.is_object() && c.contains("fails_inside")) claims.push_back(name);
  for (const auto& ax : rep["axes"]) os << ax["key"].get<std::string>() << ',';
  os << "verdict,runs,inside,ok,diverged,crashed,controller_failure,solver_failure";
  for (const auto& c : claims) os << ",fails_inside_" << c;
  for (const char* g : {"recovered", "tracking_error_bounded"}) os << ',' << g << ',' << g << "_lo," << g << "_hi";
  os << '\n';
  for (const auto& p : rep["points"]) {
    for (const auto& v : p["values"]) os << (v.is_string() ? v.get<std::string>() : v.dump()) << ',';
    const auto& r = p["report"];
    os << r["verdict"].value("status", "") << ',' << r.value("n", 0) << ','
       << (r.contains("inside_assumptions") ? csv_number(r["inside_assumptions"]["count"]) : "");
    for (const char* s : {"ok", "diverged", "crashed", "controller_failure", "solver_failure"})
      os << ',' << (r["failures"].contains(s) ? csv_number(r["failures"][s]) : "");
    for (const auto& c : claims) os << ',' << csv_number(r["claims"][c]["fails_inside"]);
    for (const char* g : {"recovered", "tracking_error_bounded"}) {
      const auto& gc = r["generic_claims"]["claims"][g];
      const bool has = gc.is_object() && gc.contains("fraction") && gc["fraction"].is_number();
      os << ',' << (has ? csv_number(gc["fraction"]) : "") << ','
         << (has ? csv_number(gc["interval_95"]["fraction"][0]) : "") << ','
         << (has ? csv_number(gc["interval_95"]["fraction"][1]) : "");
    }
    os << '\n';
  }
}

namespace {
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
  std::uint64_t shard = 0, shards = 1;
  if (a.shard_given) std::tie(shard, shards) = parse_shard(a.shard);
  const auto [begin, end] = montecarlo::shard_range(grid.size(), shard, shards);
  nlohmann::json ax = nlohmann::json::array();
  for (const Axis& x : axes) ax.push_back({{"key", x.key}, {"values", x.values}});
  const std::map<std::size_t, nlohmann::json> prior = a.resume_given ? finished_points(a.resume, ax)
                                                                     : std::map<std::size_t, nlohmann::json>{};
  probe_writable(a.output);
  install_interrupt_handlers();
  nlohmann::json rep;
  rep["schema"] = "quadsim.sweep/1";
  rep["source"] = source;
  rep["axes"] = ax;
  rep["common_random_numbers"] = "every point flies the same montecarlo.seed and environment.seed: run i has the same "
                                 "start and the same world realisation at every point";
  if (!a.preset.empty()) rep["preset"] = a.preset;
  if (shards > 1) rep["shard"] = {{"index", shard + 1}, {"count", shards}, {"points", grid.size()}};
  rep["points"] = nlohmann::json::array();
  bool complete = true;
  for (std::size_t p = begin; p < end && complete; ++p) {
    const std::vector<std::string> as = point_assignments(axes, grid[p]);
    const StudyPoint point = prepare_point(point_document(base, as), source, "--vary", point_name(as));
    if (const auto it = prior.find(p); it != prior.end()) {
      if (it->second.value("config_hash", "") != montecarlo::config_hash(point.resolved))
        throw io::ConfigError("--resume", "point " + point_name(as) + " of " + a.resume + " was flown with another config");
      rep["points"].push_back(it->second);
      continue;
    }
    const nlohmann::json r = fly_point(point, threads);
    complete = r.value("complete", false);
    nlohmann::json values = nlohmann::json::array();
    for (std::size_t d = 0; d < axes.size(); ++d) values.push_back(axes[d].values[grid[p][d]]);
    rep["points"].push_back({{"index", p},
                             {"values", values},
                             {"config_hash", r.value("config_hash", "")},
                             {"replay", point_replay(a, base, as)},
                             {"report", point_summary(r)}});
    if (!a.quiet) std::fprintf(stderr, "[sweep] point %zu/%zu done\n", p + 1 - begin, static_cast<std::size_t>(end - begin));
  }
  rep["complete"] = complete && rep["points"].size() == end - begin;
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
  CLI::Option* shard_opt = sw->add_option("--shard", a->shard, "Fly only slice K of M of the grid's points (1-based); `quadsim merge` "
                                                            "joins the slices into the unsharded report")->type_name("K/M");
  CLI::Option* resume_opt = sw->add_option("--resume", a->resume, "A partial sweep report of the same command: its finished "
                                                               "points are taken, the rest flown")->type_name("PARTIAL.json");
  sw->add_option("-o,--output", a->output, "Report file (written atomically; - = stdout)")->type_name("FILE")->capture_default_str();
  add_set_option(*sw);
  sw->add_flag("-q,--quiet", a->quiet, "No progress and no table");
  sw->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {sw, [a, n_opt, seed_opt, threads_opt, shard_opt, resume_opt] {
            a->shard_given = shard_opt->count() > 0;
            a->resume_given = resume_opt->count() > 0;
            a->n_given = n_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            return cmd_sweep(*a);
          }};
}

Command add_region(CLI::App& app) {
  auto a = std::make_shared<SweepArgs>();
  auto tilt = std::make_shared<std::string>("lin:10:170:9"), rate = std::make_shared<std::string>("lin:0:8:9"),
       speed = std::make_shared<std::string>();
  a->output = "region.json";
  a->preset = "region";
  CLI::App* r = app.add_subcommand(
      "region", "The region of attraction against the certificate: a sweep over the start's tilt x |w(0)| (or\n"
                "x |v(0)| with --speed), each cell flown over the remaining random coordinates (position, the\n"
                "directions, heading) with common random numbers. Per cell, beside the sweep's numbers: the runs\n"
                "whose statement holds or fails, the runs inside the assumptions (Theorem 2 certifies them: the\n"
                "gain condition and |w~(0)| within its certified bound), and that bound's distribution.\n"
                "tools/plot_sweep.py REPORT --z statement draws it with the certified region's contour. The same\n"
                "as quadsim sweep --vary start.tilt_deg=SPEC --vary start.body_rate=SPEC (docs/sweep.md).\n"
                "Example: quadsim region -n 100 -o out/region.json");
  r->add_option("config", a->config, "Flight configuration (file or shipped NAME; default: the default study)")->type_name("CONFIG");
  r->add_option("-c,--config", a->config, "The same as CONFIG")->type_name("CONFIG");
  r->add_option("--tilt", *tilt, "Initial tilt [deg], SPEC as sweep's (values in (0, 180])")->capture_default_str();
  r->add_option("--body-rate", *rate, "Initial |w(0)| [rad/s], SPEC as sweep's")->capture_default_str();
  r->add_option("--speed", *speed, "Initial |v(0)| [m/s] instead of the body rate (the body rate stays random)");
  CLI::Option* n_opt = r->add_option("-n,--n", a->n, "Runs per cell (default: montecarlo.n)")->type_name("N");
  CLI::Option* seed_opt = r->add_option("-s,--seed", a->seed, "Seed of every cell's sampler")->type_name("SEED");
  CLI::Option* threads_opt = r->add_option("-j,--threads", a->threads, "Worker threads")->type_name("THREADS");
  CLI::Option* shard_opt = r->add_option("--shard", a->shard, "Fly only slice K of M of the cells")->type_name("K/M");
  CLI::Option* resume_opt = r->add_option("--resume", a->resume, "A partial region report of the same command")->type_name("PARTIAL.json");
  r->add_option("-o,--output", a->output, "Report file (quadsim.sweep/1; - = stdout)")->type_name("FILE")->capture_default_str();
  add_set_option(*r);
  r->add_flag("-q,--quiet", a->quiet, "No progress and no table");
  r->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {r, [a, tilt, rate, speed, n_opt, seed_opt, threads_opt, shard_opt, resume_opt] {
            a->n_given = n_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            a->shard_given = shard_opt->count() > 0;
            a->resume_given = resume_opt->count() > 0;
            a->vary = {"start.tilt_deg=" + *tilt, speed->empty() ? "start.body_rate=" + *rate : "start.speed=" + *speed};
            return cmd_sweep(*a);
          }};
}

}  // namespace quadsim::cli
