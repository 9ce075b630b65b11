// `quadsim margin`: the critical value of one config key, where the study's failure probability of a claim
// (or of the flight status) crosses a level, by bisection with sequential Clopper–Pearson decisions on
// common random numbers (montecarlo/margin.hpp; docs/margin.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "common.hpp"
#include "report_print.hpp"
#include "provenance.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/margin.hpp"
#include "quadsim/verify/assumptions.hpp"
#include "study_point.hpp"
#include "table.hpp"
#include "until_bound.hpp"

namespace quadsim::cli {
namespace {

struct MarginArgs {
  std::string config, output = "margin.json", vary, claim, level = "0.01", confidence = "0.95", rel_tol = "0.1",
              abs_tol, grid, first_batch = "100", max_runs = "3200", scan = "3", max_points, seed, threads;
  bool log = false, inside = false, quiet = false, json = false;
  bool seed_given = false, threads_given = false, abs_tol_given = false, grid_given = false, max_points_given = false;
};

/// What counts as a failure of one run, and when a run is judged at all.
struct Criterion {
  enum Kind { Status, Claim, Generic, Theorem, Assumption } kind = Status;
  int index = 0;          ///< Claim: the claim set's index; Generic: kGenericClaimNames' index
  std::string name;       ///< as the report names it
  std::string assumption; ///< Assumption: theorem2_assumption_names entry
  bool inside = false;    ///< only runs inside the claim's assumptions are judged
};

Criterion parse_criterion(const std::string& text, bool inside, const verify::CheckedModel& model) {
  Criterion c;
  c.inside = inside;
  c.name = text;
  const std::string claim = canonical_claim(text);
  if (text == "status") {
    c.kind = Criterion::Status;
  } else if (text == "theorem") {
    c.kind = Criterion::Theorem;
  } else if (text.rfind("assumption:", 0) == 0) {
    c.kind = Criterion::Assumption;
    c.assumption = text.substr(11);
    if (std::string(model.claim_set_name()) != "kang")
      throw io::ConfigError("--claim", "assumption:NAME needs the kang claim set (Theorem 2's assumptions); this "
                                       "config's controller has \"" + std::string(model.claim_set_name()) + "\"");
    bool known = c.assumption == verify::kOmegaAssumptionName;
    std::string names;
    for (const char* n : verify::kConfigAssumptionNames) {
      known |= c.assumption == n;
      names += std::string(n) + ", ";
    }
    names += verify::kOmegaAssumptionName;
    if (!known) throw io::ConfigError("--claim", "unknown assumption \"" + c.assumption + "\" (one of " + names + ")");
  } else {
    std::string names = "status, theorem, assumption:NAME";
    for (int i = 0; i < model.own_claim_count(); ++i) {
      names += std::string(", ") + model.own_claim_name(i);
      if (claim == model.own_claim_name(i)) return Criterion{Criterion::Claim, i, claim, "", inside};
    }
    for (int i = 0; i < verify::kGenericClaimCount; ++i) {
      names += std::string(", ") + verify::kGenericClaimNames[i];
      if (claim == verify::kGenericClaimNames[i]) {
        // The generic claims are judged against the reference for every run: they have no assumptions.
        if (inside) throw io::ConfigError("--inside", "applies to a claim of the claim set or to theorem, not to " + text);
        return Criterion{Criterion::Generic, i, claim, "", inside};
      }
    }
    throw io::ConfigError("--claim", "unknown claim \"" + text + "\" for this config (one of " + names + "; " +
                                         claim_alias_help() + ")");
  }
  if (inside && c.kind != Criterion::Claim && c.kind != Criterion::Theorem)
    throw io::ConfigError("--inside", "applies to a claim of the claim set or to theorem, not to " + text);
  return c;
}

bool listed(const std::string& list, const std::string& name) {
  std::stringstream ss(list);
  for (std::string part; std::getline(ss, part, ',');)
    if (part == name) return true;
  return false;
}

/// +1 failed, 0 held, −1 not judged.
int judge(const Criterion& c, const montecarlo::RunRecord& r) {
  if (r.status == "solver_failure") return -1;
  switch (c.kind) {
    case Criterion::Status: return r.status != "ok" ? 1 : 0;
    case Criterion::Assumption:
      if (listed(r.unknown_assumptions, c.assumption)) return -1;
      return listed(r.failed_assumptions, c.assumption) ? 1 : 0;
    case Criterion::Generic:
      return r.generic[c.index] == verify::Outcome::NotJudged ? -1 : r.generic[c.index] == verify::Outcome::Fails;
    case Criterion::Claim:
      if (c.inside && r.claim_assumptions[c.index] != verify::Tristate::True) return -1;
      return r.claim[c.index] == verify::Outcome::NotJudged ? -1 : r.claim[c.index] == verify::Outcome::Fails;
    case Criterion::Theorem: break;
  }
  bool fails = false, unjudged = false, outside = false;
  for (int i = 0; i < r.claim_count; ++i)
    if (r.theorem_mask >> i & 1u) {
      fails |= r.claim[i] == verify::Outcome::Fails;
      unjudged |= r.claim[i] == verify::Outcome::NotJudged;
      outside |= r.claim_assumptions[i] != verify::Tristate::True;
    }
  if (c.inside && outside) return -1;
  return fails ? 1 : unjudged ? -1 : 0;
}

std::string what_text(const Criterion& c, const std::string& key) {
  std::string w = c.kind == Criterion::Status ? "a flight ends other than ok"
                  : c.kind == Criterion::Theorem ? "some claim of the theorem's statement fails"
                  : c.kind == Criterion::Assumption ? "Theorem 2's assumption " + c.assumption + " is false"
                                                    : "the claim " + c.name + " fails";
  if (c.inside) w += " (runs inside that claim's assumptions only)";
  return "P(" + w + " | judged) as a function of " + key;
}

/// The value as a --set assignment: an integer when it is one (a rate in Hz stays "53", not "53.0").
std::string assignment(const std::string& key, double x) {
  if (x == std::round(x) && std::abs(x) < 1e15) return key + "=" + std::to_string(static_cast<long long>(x));
  return key + "=" + nlohmann::json(x).dump();
}

/// The points' studies, kept so that a further look flies only its new runs.
class Flights {
 public:
  Flights(nlohmann::json base, std::string source, std::string key, Criterion crit, unsigned threads, bool quiet)
      : base_(std::move(base)), source_(std::move(source)), key_(std::move(key)), crit_(std::move(crit)),
        threads_(threads), quiet_(quiet) {}

  StudyPoint point(double x) const {
    const std::string as = assignment(key_, x);
    return prepare_point(point_document(base_, {as}), source_, "--vary", as);
  }

  montecarlo::MarginCounts operator()(double x, std::uint64_t begin, std::uint64_t end) {
    auto it = cache_.find(x);
    if (it == cache_.end()) it = cache_.emplace(x, Cached{point(x), {}}).first;
    Cached& c = it->second;
    c.study.mc.n = end;
    montecarlo::BatchOptions opt;
    opt.threads = threads_;
    opt.stop = &stop_flag();
    opt.prior = &c.records;
    montecarlo::BatchResult b = montecarlo::run_batch(c.study.model, c.study.mc, opt);
    c.records = std::move(b.records);
    montecarlo::MarginCounts counts;
    counts.complete = b.complete;
    for (std::uint64_t i = begin; i < end && i < c.records.size(); ++i) {
      const int j = judge(crit_, c.records[i]);
      counts.judged += j >= 0;
      counts.failures += j == 1;
    }
    if (!quiet_)
      std::fprintf(stderr, "[margin] %s: %zu runs flown\n", assignment(key_, x).c_str(), static_cast<std::size_t>(end));
    return counts;
  }

  /// Up to 5 failing run indices at x (for replay).
  std::vector<std::uint64_t> failing(double x) const {
    std::vector<std::uint64_t> out;
    const auto it = cache_.find(x);
    if (it != cache_.end())
      for (const auto& r : it->second.records)
        if (out.size() < 5 && r.done && judge(crit_, r) == 1) out.push_back(r.index);
    return out;
  }

 private:
  struct Cached {
    StudyPoint study;
    std::vector<montecarlo::RunRecord> records;
  };
  nlohmann::json base_;
  std::string source_, key_;
  Criterion crit_;
  unsigned threads_;
  bool quiet_;
  std::map<double, Cached> cache_;
};

std::pair<std::string, std::pair<double, double>> parse_vary(const std::string& text) {
  const std::size_t eq = text.find('=');
  const std::size_t colon = text.find(':', eq == std::string::npos ? 0 : eq);
  if (eq == std::string::npos || eq == 0 || colon == std::string::npos)
    throw io::ConfigError("--vary", "must be KEY=a:b, the bracket searched (got \"" + text + "\")");
  const double a = finite_number(text.substr(eq + 1, colon - eq - 1), "--vary", text);
  const double b = finite_number(text.substr(colon + 1), "--vary", text);
  if (!(a < b)) throw io::ConfigError("--vary", "\"" + text + "\": needs a < b");
  return {text.substr(0, eq), {a, b}};
}

montecarlo::MarginOptions margin_options(const MarginArgs& a, double lo, double hi) {
  montecarlo::MarginOptions o;
  o.a = lo;
  o.b = hi;
  o.log_scale = a.log;
  if (a.log && !(lo > 0)) throw io::ConfigError("--log", "needs a bracket a:b with a > 0");
  o.level = probability_option("--level", a.level);
  o.confidence = probability_option("--confidence", a.confidence);
  o.rel_tol = a.rel_tol == "0" ? 0.0 : real_option("--rel-tol", a.rel_tol, 0.0, 1.0, "[0, 1]");
  o.abs_tol = a.abs_tol_given ? real_option("--abs-tol", a.abs_tol, 0.0, 1e300, "(0, inf)") : 0.0;
  if (o.rel_tol == 0 && o.abs_tol == 0) throw io::ConfigError("--rel-tol", "is 0: give --abs-tol");
  if (!a.log && lo < 0 && hi > 0 && o.abs_tol == 0)
    throw io::ConfigError("--abs-tol", "is needed when the bracket contains 0 (a relative width means nothing there)");
  o.grid = a.grid_given ? real_option("--grid", a.grid, 0.0, 1e300, "(0, inf)") : 0.0;
  o.first_batch = numeric_option("--first-batch", a.first_batch, 1, 1'000'000);
  o.max_runs = numeric_option("--max-runs", a.max_runs, o.first_batch, kMaxRuns);
  o.scan = static_cast<int>(numeric_option("--scan", a.scan, 0, 50));
  if (a.max_points_given) o.max_points = static_cast<int>(numeric_option("--max-points", a.max_points, 2 + o.scan, 1000));
  o.stop = &stop_flag();
  return o;
}


nlohmann::json point_json(const montecarlo::MarginPoint& p, const Flights& flights, const std::string& key,
                          const std::string& config_word, std::uint64_t seed) {
  nlohmann::json j = {{"value", p.x},
                      {"runs", p.runs},
                      {"judged", p.judged},
                      {"failures", p.failures},
                      {"fraction", p.judged ? nlohmann::json(double(p.failures) / double(p.judged)) : nlohmann::json()},
                      {"interval", {p.bound.lo, p.bound.hi}},
                      {"side", montecarlo::to_string(p.side)},
                      {"looks", p.looks}};
  j["failing_runs"] = flights.failing(p.x);
  j["replay"] = "quadsim montecarlo " + config_word + "--set " + shell_word(assignment(key, p.x)) + " -n " +
                std::to_string(p.runs) + " -s " + std::to_string(seed) + " -o margin_point.json";
  return j;
}

std::string statement(const montecarlo::MarginResult& r, const std::string& what, const montecarlo::MarginOptions& o) {
  char b[640];
  if (!r.bracket_valid()) return "no bracket: " + r.reason;
  std::snprintf(b, sizeof b,
                "With probability >= %s every decision of the search is right (each one-sided Clopper-Pearson bound at "
                "1 - %.3g, union bound over %d points x %d looks). Then, if %s is monotone over [%.6g, %.6g], it "
                "crosses %.6g inside [%.6g, %.6g].",
                verify::percent_text(o.confidence).c_str(), r.beta, r.max_points, montecarlo::margin_looks(o),
                what.c_str(), o.a, o.b, o.level, r.lo, r.hi);
  return b;
}

}  // namespace

void print_margin(std::ostream& os, const nlohmann::json& rep) {
  TextTable t({rep["key"].get<std::string>(), "runs", "failures", "fraction", "interval (1 - 2 beta)", "side"});
  std::vector<nlohmann::json> pts(rep["points"].begin(), rep["points"].end());
  std::sort(pts.begin(), pts.end(), [](const auto& p, const auto& q) { return p["value"] < q["value"]; });
  for (const auto& p : pts)
    t.add({number_cell(p["value"]), std::to_string(p["judged"].get<std::uint64_t>()) + " judged of " +
                                        std::to_string(p["runs"].get<std::uint64_t>()),
           std::to_string(p["failures"].get<std::uint64_t>()), number_cell(p["fraction"]),
           "[" + number_cell(p["interval"][0]) + ", " + number_cell(p["interval"][1]) + "]", p["side"]});
  t.print(os);
  os << "status: " << rep["status"].get<std::string>() << " (" << rep["reason"].get<std::string>() << ")\n";
  if (rep["critical"].is_object())
    os << "critical " << rep["key"].get<std::string>() << " in [" << number_cell(rep["critical"]["lo"]) << ", "
       << number_cell(rep["critical"]["hi"]) << "]\n";
  os << rep["statement"].get<std::string>() << "\n" << rep["flights"].get<std::uint64_t>() << " flights.\n";
}

namespace {

int cmd_margin(const MarginArgs& a) {
  if (a.vary.empty()) throw io::ConfigError("--vary", "give the key and bracket to search, e.g. --vary controller.rate_hz=20:400");
  if (a.claim.empty()) throw io::ConfigError("--claim", "give what fails: a claim NAME, status, theorem or assumption:NAME");
  const auto [key, ab] = parse_vary(a.vary);
  montecarlo::MarginOptions o = margin_options(a, ab.first, ab.second);
  const unsigned threads = a.threads_given ? static_cast<unsigned>(numeric_option("--threads", a.threads, 1, kMaxThreads)) : 0;
  check_report_path(a.output);
  const nlohmann::json base = search_base_document(a.config, nullptr, a.seed_given ? &a.seed : nullptr);
  const std::string source = a.config.empty() ? "<embedded default>" : a.config;
  // Both ends are validated (and the criterion checked against the claim set) before the first flight.
  Flights probe(base, source, key, Criterion{}, threads, true);
  const StudyPoint at_a = probe.point(o.a);
  (void)probe.point(o.b);
  const Criterion crit = parse_criterion(a.claim, a.inside, *at_a.model);
  probe_writable(a.output);
  install_interrupt_handlers();
  Flights flights(base, source, key, crit, threads, a.quiet);
  const montecarlo::MarginResult r = montecarlo::find_margin(o, std::ref(flights));
  const std::string what = what_text(crit, key);
  nlohmann::json rep;
  rep["schema"] = "quadsim.margin/1";
  rep["source"] = source;
  rep["key"] = key;
  rep["bracket"] = {o.a, o.b};
  rep["scale"] = o.log_scale ? "log" : "lin";
  rep["criterion"] = {{"claim", crit.name}, {"inside_only", crit.inside}, {"what", what}};
  rep["level"] = o.level;
  rep["confidence"] = o.confidence;
  rep["tolerance"] = {{"rel", o.rel_tol}, {"abs", o.abs_tol}, {"grid", o.grid}};
  rep["status"] = montecarlo::to_string(r.status);
  rep["reason"] = r.reason;
  rep["increasing"] = r.increasing;
  rep["critical"] = r.bracket_valid() ? nlohmann::json{{"lo", r.lo}, {"hi", r.hi}} : nlohmann::json();
  rep["statement"] = statement(r, what, o);
  rep["flights"] = r.flights;
  rep["max_points"] = r.max_points;
  rep["looks"] = montecarlo::margin_looks(o);
  rep["beta"] = r.beta;
  rep["first_batch"] = o.first_batch;
  rep["max_runs"] = o.max_runs;
  rep["seed"] = at_a.mc.seed;
  rep["common_random_numbers"] = "every point flies runs 0, 1, ... of the same montecarlo.seed: run i has the same start "
                                 "and world realisation at every value";
  const std::string config_word = a.config.empty() ? "" : "-c " + shell_word(a.config) + " ";
  rep["points"] = nlohmann::json::array();
  for (const auto& p : r.points) rep["points"].push_back(point_json(p, flights, key, config_word, at_a.mc.seed));
  if (!overrides().empty()) rep["overrides"] = overrides();
  rep["provenance"] = provenance();
  io::write_json_atomic(a.output, rep);
  if (a.json) {
    if (!io::writes_to_stdout(a.output)) std::cout << rep.dump(2) << '\n';
  } else if (!a.quiet) {
    print_margin(table_stream(a.output), rep);
  }
  if (r.status == montecarlo::MarginStatus::Interrupted) return kExitInterrupted;
  return r.bracket_valid() ? kExitOk : kExitNotOk;
}

}  // namespace

Command add_margin(CLI::App& app) {
  auto a = std::make_shared<MarginArgs>();
  CLI::App* m = app.add_subcommand(
      "margin", "The critical value of one config key: where the study's failure probability (of a claim, of the\n"
                "theorem's statement, of an assumption, or of the flight status) crosses --level, as a bracket\n"
                "[lo, hi] with a confidence statement. Bisection whose decisions are sequential exact (Clopper-\n"
                "Pearson) tests on common random numbers: a point flies more runs (100, 200, ... --max-runs) only\n"
                "while its interval straddles the level. Refuses (exit 3, saying where) when the ends fall on one\n"
                "side or the flights show the fraction is not monotone. docs/margin.md. Exit 0 bracket found,\n"
                "2 bad option or config, 3 refused, 130 interrupted (the report of the points so far is written).\n"
                "Example: quadsim margin --vary controller.rate_hz=20:400 --log --grid 1 --claim status");
  m->add_option("config", a->config, "Flight configuration (file or shipped NAME; default: the default study)")->type_name("CONFIG");
  m->add_option("-c,--config", a->config, "The same as CONFIG")->type_name("CONFIG");
  m->add_option("--vary", a->vary, "KEY=a:b: the config key and the bracket searched")->type_name("KEY=a:b");
  m->add_option("--claim", a->claim,
                "What fails: a claim of the claim set or a generic claim (recovered, tracking_error_bounded; short\n"
                "names: " + claim_alias_help() + "), theorem (some claim of the theorem's statement), status (a\n"
                "flight not ok) or assumption:NAME (a Theorem 2 assumption false)")
      ->type_name("NAME");
  m->add_flag("--inside", a->inside, "Judge only the runs inside the claim's assumptions (a claim or theorem)");
  m->add_option("--level", a->level, "The failure probability whose crossing is sought")->capture_default_str();
  m->add_option("--confidence", a->confidence, "Of all the search's decisions together")->capture_default_str();
  m->add_option("--rel-tol", a->rel_tol, "Stop when hi - lo <= rel-tol x the bracket's midpoint")->capture_default_str();
  CLI::Option* abs_opt = m->add_option("--abs-tol", a->abs_tol, "... or <= this width (needed when the bracket contains 0)");
  CLI::Option* grid_opt = m->add_option("--grid", a->grid, "Fly only multiples of this step (e.g. 1 for a rate in Hz)");
  m->add_flag("--log", a->log, "Bisect in log(value) (a > 0; rates, latencies, intensities)");
  m->add_option("--first-batch", a->first_batch, "Runs of a point's first look (each further look doubles)")->capture_default_str();
  m->add_option("--max-runs", a->max_runs, "Runs of a point's last look (undecided after it)")->capture_default_str();
  m->add_option("--scan", a->scan, "Interior points decided before bisecting (catch a non-monotone fraction)")->capture_default_str();
  CLI::Option* mp_opt = m->add_option("--max-points", a->max_points, "Points the confidence statement covers (default: "
                                                                     "what the tolerance needs, + 3)");
  CLI::Option* seed_opt = m->add_option("-s,--seed", a->seed, "Seed of every point's sampler")->type_name("SEED");
  CLI::Option* threads_opt = m->add_option("-j,--threads", a->threads, "Worker threads; the report does not depend on it")
                                 ->type_name("THREADS");
  m->add_option("-o,--output", a->output, "Report file (written atomically; - = stdout)")->type_name("FILE")->capture_default_str();
  add_set_option(*m);
  m->add_flag("-q,--quiet", a->quiet, "No progress and no table");
  m->add_flag("--json", a->json, "Print the report JSON on stdout instead of the table");
  return {m, [a, abs_opt, grid_opt, mp_opt, seed_opt, threads_opt] {
            a->abs_tol_given = abs_opt->count() > 0;
            a->grid_given = grid_opt->count() > 0;
            a->max_points_given = mp_opt->count() > 0;
            a->seed_given = seed_opt->count() > 0;
            a->threads_given = threads_opt->count() > 0;
            return cmd_margin(*a);
          }};
}

}  // namespace quadsim::cli
