// `quadsim show REPORT`: any report read back as the command that wrote it prints it, with what the
// terminal of a study leaves out: the distributions' quantiles and (a falsify report) the best flight.
// --json prints the report without its bulk (the per-run table, the resolved config, provenance).
#include <cstdio>
#include <iostream>

#include "common.hpp"
#include "report_print.hpp"
#include "sweep_report.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

/// Every distribution of a study (claims' and generic) as one table of quantiles.
void print_distributions(std::ostream& os, const nlohmann::json& rep) {
  TextTable t({"quantity", "count", "min", "p1", "p5", "median", "p95", "max"});
  auto add = [&](const std::string& prefix, const nlohmann::json& d) {
    for (const auto& [name, q] : d.items()) {
      if (!q.is_object() || !q.contains("count")) continue;
      t.add({prefix + name, q["count"].dump(), number_cell(q.value("min", nlohmann::json())),
             number_cell(q.value("p1", nlohmann::json())), number_cell(q.value("p5", nlohmann::json())),
             number_cell(q.value("median", nlohmann::json())), number_cell(q.value("p95", nlohmann::json())),
             number_cell(q.value("max", nlohmann::json()))});
    }
  };
  if (rep.contains("distributions")) add("", rep["distributions"]);
  if (rep.contains("generic_claims") && rep["generic_claims"].contains("distributions"))
    add("generic: ", rep["generic_claims"]["distributions"]);
  if (t.rows() <= 1) return;
  os << "distributions over the finished runs:\n";
  t.print(os);
}

void print_falsify(std::ostream& os, const nlohmann::json& rep) {
  os << "falsify: claim " << rep.value("claim", "") << ", method " << rep.value("method", "") << ", seed "
     << rep["seed"].dump() << ", " << rep["flights_used"].dump() << " of " << rep["budget"].dump() << " flights ("
     << rep.value("stopped", "") << ")" << (rep.value("complete", true) ? "" : ", INCOMPLETE") << "\n";
  os << (rep.value("violation_found", false) ? "violation found at flight " + rep["flights_to_first_violation"].dump()
                                             : std::string("no violation"))
     << (rep.value("inside_only", false) ? " (inside the assumptions only)" : "") << "\n";
  const auto& b = rep["best"];
  if (b.is_object())
    os << "best flight: margin " << number_cell(b.value("margin", nlohmann::json())) << ", value "
       << number_cell(b.value("value", nlohmann::json())) << " against " << number_cell(rep.value("threshold", nlohmann::json()))
       << ", status " << b.value("status", "") << ", assumptions " << b.value("assumptions", "") << "\n";
  const auto& r = rep["rate_refinement"];
  if (r.is_object()) os << "rate refinement: " << r.value("kind", "") << ": " << r.value("reason", "") << "\n";
  if (b.is_object() && b.contains("replay")) os << "replay: " << b["replay"].get<std::string>() << "\n";
}

/// Each point's worst run per failing claim, with the two commands that replay it.
void print_sweep_worst(std::ostream& os, const nlohmann::json& rep) {
  bool header = false;
  for (const auto& p : rep["points"]) {
    const auto& w = p["report"].value("worst_runs", nlohmann::json::object());
    if (w.empty() || !p.contains("replay")) continue;
    if (!header) os << "worst runs per point (fly the point, then replay the run):\n";
    header = true;
    std::string runs;
    for (const auto& [claim, index] : w.items()) runs += (runs.empty() ? "" : ", ") + claim + " run " + index.dump();
    os << "  " << p["values"].dump() << ": " << runs << "\n    " << p["replay"].get<std::string>()
       << " && quadsim run --replay sweep_point.json --index I\n";
  }
}

/// The report without what only a machine reading every run needs.
nlohmann::json slim(nlohmann::json rep) {
  for (const char* k : {"runs", "config", "provenance", "history"}) rep.erase(k);
  return rep;
}

int cmd_show(const std::string& path, bool json) {
  const nlohmann::json rep = read_json_file(path);
  const std::string schema = rep.is_object() ? rep.value("schema", "") : "";
  const char* known[] = {"quadsim.montecarlo/2", "quadsim.sweep/1", "quadsim.margin/1", "quadsim.compare/1",
                         "quadsim.importance/1", "quadsim.falsify/1"};
  bool ok = false;
  for (const char* k : known) ok |= schema == k;
  if (!ok)
    throw io::ConfigError("report", path + ": not a report show reads (schema \"" + schema + "\"; it reads " +
                                        "quadsim.montecarlo/2, sweep/1, margin/1, compare/1, importance/1, falsify/1)");
  if (json) {
    std::cout << slim(rep).dump(2) << '\n';
    return kExitOk;
  }
  std::ostream& os = std::cout;
  if (schema == "quadsim.montecarlo/2") {
    print_study(os, rep, path);
    if (rep.contains("rate_refinement") && rep["rate_refinement"].contains("text"))
      os << "rate refinement: " << rep["rate_refinement"]["text"].get<std::string>() << "\n";
    print_distributions(os, rep);
  } else if (schema == "quadsim.sweep/1") {
    print_sweep(os, rep);
    print_sweep_worst(os, rep);
  } else if (schema == "quadsim.margin/1") {
    print_margin(os, rep);
  } else if (schema == "quadsim.compare/1") {
    print_compare(os, rep, path);
  } else if (schema == "quadsim.importance/1") {
    print_importance_report(os, rep, path);
  } else {
    print_falsify(os, rep);
  }
  return kExitOk;
}

}  // namespace

Command add_show(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* s = app.add_subcommand(
      "show", "Print any report as the command that wrote it does: a montecarlo study's verdict, statuses, failed\n"
              "claims with their worst runs and replay commands, the runs outside by failed assumption, the inside\n"
              "runs' margins against each threshold, the rate refinement and every distribution's quantiles; a\n"
              "sweep's, margin's, compare's, importance's or falsify's table. --json: the report without its per-run\n"
              "table, resolved config and provenance, for scripts. Exit 0, 2 for a file that is not such a report.\n"
              "Example: quadsim show out/montecarlo.json");
  s->add_option("report", *path, "A report (montecarlo, sweep, margin, compare, importance, falsify)")->required()->type_name("REPORT");
  s->add_flag("--json", *json, "Print the slimmed report JSON instead of the tables");
  return {s, [path, json] { return cmd_show(*path, *json); }};
}

}  // namespace quadsim::cli
