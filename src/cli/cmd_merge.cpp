// `quadsim merge`: shard reports of one study into the report a single run would give.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common.hpp"
#include "provenance.hpp"
#include "quadsim/io/output.hpp"
#include "quadsim/montecarlo/study_refinement.hpp"
#include "sweep_report.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

/// Shards of a sweep (`sweep --shard K/M`) into the unsharded sweep report.
int merge_sweeps(const std::vector<nlohmann::json>& shards, const std::string& out, bool out_given, bool json) {
  nlohmann::json merged;
  try {
    merged = merge_sweep_reports(shards);
  } catch (const std::runtime_error& e) {
    throw io::ConfigError("", e.what());
  }
  check_report_path(out);
  std::error_code ec;
  if (!out_given && std::filesystem::exists(out, ec))
    throw io::ConfigError("--output", out + " exists and merge replaces a file only when told to: give -o " + out);
  probe_writable(out);
  merged["provenance"] = provenance();
  io::write_json_atomic(out, merged);
  if (json) {
    if (!io::writes_to_stdout(out)) std::cout << merged.dump(2) << '\n';
  } else {
    print_sweep(table_stream(out), merged);
  }
  if (merged.contains("missing_points")) {
    std::fprintf(stderr, "error: merge: point(s) %s of the sweep missing: %s is marked complete=false\n",
                 merged["missing_points"].dump().c_str(), out.c_str());
    return kExitRuntime;
  }
  return kExitOk;
}

int cmd_merge(const std::vector<std::string>& inputs, const std::string& out, bool out_given, bool json) {
  // The inputs first: a bad input (a folder, not a report, another study) is the error to hear about.
  std::vector<nlohmann::json> shards;
  for (const auto& p : inputs) shards.push_back(read_json_file(p));
  if (!shards.empty() && shards[0].value("schema", "") == "quadsim.sweep/1") return merge_sweeps(shards, out, out_given, json);
  nlohmann::json merged;
  try {
    merged = io::merge_reports(shards);
  } catch (const std::runtime_error& e) {
    throw io::ConfigError("", e.what());
  }
  montecarlo::merge_rate_refinements(merged, shards);
  check_report_path(out);
  std::error_code ec;
  if (!out_given && std::filesystem::exists(out, ec))
    throw io::ConfigError("--output", out + " exists and merge replaces a file only when told to: give -o " +
                                                   out + " to replace it, or -o ANOTHER.json");
  probe_writable(out);
  fill_replay_commands(merged, out);
  merged["provenance"] = provenance();
  io::write_json_atomic(out, merged);
  std::fprintf(stderr, "merged %zu reports into %s (complete: %s)\n", inputs.size(), out.c_str(),
               merged["complete"].get<bool>() ? "yes" : "no");
  if (json) {
    if (!io::writes_to_stdout(out)) std::cout << merged.dump(2) << '\n';  // with -o -, once
  } else {
    print_study(table_stream(out), merged, out);  // on stderr when the report is on stdout
  }
  if (merged.contains("missing_shards")) {
    // Written (nothing lost), but not a success: name what is missing.
    std::fprintf(stderr, "error: merge: shard(s) %s of %s missing: %s is marked complete=false\n",
                 merged["missing_shards"]["indices"].dump().c_str(), merged["missing_shards"]["of"].dump().c_str(),
                 out.c_str());
    return kExitRuntime;
  }
  if (!merged["complete"].get<bool>()) {
    // A shard that was interrupted (its report complete: false) is there but partial: not a success either.
    nlohmann::json partial = nlohmann::json::array();
    for (const auto& s : shards)
      if (!s.value("complete", true)) partial.push_back(s.contains("shard") ? s["shard"].value("index", 0) : 1);
    std::fprintf(stderr, "error: merge: shard(s) %s partial (interrupted; continue each with montecarlo --resume): %s "
                 "is marked complete=false\n", partial.dump().c_str(), out.c_str());
    return kExitRuntime;
  }
  return merged["verdict"]["status"] == "fails" ? kExitNotOk : kExitOk;
}

}  // namespace

Command add_merge(CLI::App& app) {
  auto in = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>("montecarlo.json");
  auto json = std::make_shared<bool>(false);
  CLI::App* merge = app.add_subcommand("merge", "Combine shard reports of one study into the report a single run would give.\n"
                                                "Exit 0 when merged and the verdict is not \"fails\", 3 when it is (as montecarlo),\n"
                                                "2 when the reports do not belong together, 1 when a shard is missing or partial\n"
                                                "(the report is still written, marked complete: false).\n"
                                                "Example: quadsim merge shard*.json -o all.json");
  merge->add_option("reports", *in, "Shard reports")->required();
  CLI::Option* out_opt =
      merge->add_option("-o,--output", *out, "Merged report (default montecarlo.json, which merge refuses to replace\n"
                                             "if it exists; an explicit -o FILE replaces FILE; - = stdout, the table\n"
                                             "then on stderr; docs/outputs_paths.md)")
          ->type_name("FILE");
  merge->add_flag("--json", *json, "Print the merged report on stdout instead of the claim table");
  return {merge, [in, out, json, out_opt] { return cmd_merge(*in, *out, out_opt->count() > 0, *json); }};
}

}  // namespace quadsim::cli
