// `quadsim export`: a study report's per-run table as CSV, with each run's initial state.
#include <array>
#include <cstdio>
#include <filesystem>

#include "common.hpp"
#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim/io/output.hpp"
#include "sweep_report.hpp"

namespace quadsim::cli {
namespace {

/// One CSV field: numbers as JSON writes them (round-trip exact), booleans true/false, null empty (NaN
/// for pandas and R), strings quoted when they contain a comma, quote or newline.
std::string csv_field(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) return v.dump();
  const std::string t = v.is_string() ? v.get<std::string>() : v.dump();
  if (t.find_first_of(",\"\n\r") == std::string::npos) return t;
  std::string q = "\"";
  for (char c : t) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

/// The unit of a per-run column, by name ("1" dimensionless, "bool" true/false/empty, "text", "count"); ""
/// for a column this table does not know (a new one: its unit is in docs/outputs.md).
std::string column_unit(const std::string& c) {
  static const std::pair<const char*, const char*> exact[] = {
      {"index", "count"}, {"x0", "m"}, {"y0", "m"}, {"z0", "m"}, {"vx0", "m/s"}, {"vy0", "m/s"}, {"vz0", "m/s"},
      {"qw0", "1"}, {"qx0", "1"}, {"qy0", "1"}, {"qz0", "1"}, {"wx0", "rad/s"}, {"wy0", "rad/s"}, {"wz0", "rad/s"},
      {"tilt0_deg", "deg"}, {"body_rate0", "rad/s"}, {"speed0", "m/s"}, {"min_ud_norm", "m/s^2"}, {"min_qtilde0", "1"},
      {"decay_rate", "1/s"}, {"decay_rate_uncertainty", "1/s"}, {"r_squared", "1"}, {"max_relative_increase", "1"},
      {"convergence_time", "s"}, {"position_error", "m"}, {"velocity_error", "m/s"}, {"attitude_error_deg", "deg"},
      {"body_rate_error", "rad/s"}, {"omega_tilde0", "rad/s"}, {"omega_tilde0_bound", "rad/s"}, {"t_end", "s"},
      {"converged_ratio", "1"}, {"recovery_ratio", "1"}, {"max_position_error", "m"}, {"max_velocity_error", "m/s"},
      {"rms_position_error", "m"}, {"rms_velocity_error", "m/s"}, {"peak_rotor_speed", "rad/s"},
      {"time_at_rotor_limit", "s"}, {"altitude_lost", "m"}, {"steps", "count"}, {"rhs_evals", "count"},
      {"status", "text"}, {"message", "text"}, {"assumptions", "text"}, {"failed_assumptions", "text"},
      {"unknown_assumptions", "text"}, {"failed_claims", "text"}, {"not_judged", "text"}, {"converged_quantity", "text"},
      {"inside_assumptions", "bool"}, {"all_claims_hold", "bool"}, {"theorem2_claims_hold", "bool"},
      {"generic_claims_hold", "bool"}};
  for (const auto& [name, unit] : exact)
    if (c == name) return unit;
  if (c.rfind("claim_value_", 0) == 0) return "the claim's value (docs/verdicts.md)";
  if (c.rfind("claim_", 0) == 0 || c.rfind("generic_", 0) == 0) return "bool";
  if (c.rfind("assumptions_", 0) == 0) return "text";
  if (c.rfind("model_error_", 0) == 0) return "1";  // a factor on the nominal parameter
  return "";
}

/// FILE.units.json beside FILE.csv (runs.csv: runs.units.json), as `run` writes trajectory.units.json; none
/// for standard output, a device or a FIFO.
void write_units_sidecar(const std::string& csv_path, const std::vector<std::string>& columns) {
  std::error_code ec;
  if (io::is_stdout_path(csv_path) || (std::filesystem::exists(csv_path, ec) && !std::filesystem::is_regular_file(csv_path, ec)))
    return;
  std::filesystem::path p(csv_path);
  const std::filesystem::path sidecar = p.parent_path() / (p.stem().string() + ".units.json");
  nlohmann::json units = nlohmann::json::object();
  for (const auto& c : columns) units[c] = column_unit(c);
  io::write_json_atomic(sidecar.string(), {{"file", p.filename().string()}, {"units", units}});
}

/// The 13 initial-state values of run `index` (x0..wz0 of kInitialStateColumns).
std::array<double, 13> initial_state_row(const montecarlo::MonteCarloConfig& mc, std::uint64_t index) {
  const io::InitialStateConfig x0 = montecarlo::initial_state_of(mc, index);
  return {x0.position_W.x(), x0.position_W.y(), x0.position_W.z(), x0.velocity_W.x(), x0.velocity_W.y(),
          x0.velocity_W.z(), x0.attitude_WB.w(), x0.attitude_WB.x(), x0.attitude_WB.y(), x0.attitude_WB.z(),
          x0.body_rate_B.x(), x0.body_rate_B.y(), x0.body_rate_B.z()};
}

constexpr const char* kInitialStateColumns[] = {"x0", "y0", "z0", "vx0", "vy0", "vz0", "qw0", "qx0", "qy0", "qz0",
                                                "wx0", "wy0", "wz0"};

/// A compare report (quadsim.compare/1): one row per configuration and start, its configuration's name and
/// controller first, then the start's initial state (every configuration flies the same starts, drawn by the
/// report's `sampling` under the first configuration's limits) and that configuration's per-run columns.
int export_compare(const nlohmann::json& rep, const std::string& report_path, const std::string& csv_path) {
  const nlohmann::json& list = rep.at("configurations");
  if (!list.is_array() || list.empty())
    throw io::ConfigError("", report_path + ": a compare report without configurations");
  nlohmann::json doc = list[0].at("config");
  doc["montecarlo"] = rep.at("sampling");
  const montecarlo::MonteCarloConfig mc = io::parse_study(doc, report_path).mc;
  std::vector<std::string> cols;  // the per-run columns, in the first configuration's order
  for (const auto& [name, col] : list[0].at("runs").items())
    if (name != "index") cols.push_back(name);
  std::size_t rows = 0;
  io::write_file_atomic(csv_path, [&](std::ostream& os) {
    os << "configuration,controller,index";
    for (const char* c : kInitialStateColumns) os << ',' << c;
    for (const auto& c : cols) os << ',' << c;
    os << '\n';
    for (const auto& e : list) {
      const nlohmann::json& t = e.at("runs");
      for (std::size_t i = 0; i < t.at("index").size(); ++i, ++rows) {
        const std::uint64_t index = t["index"][i].get<std::uint64_t>();
        os << csv_field(e.at("name")) << ',' << csv_field(e.at("controller")) << ',' << index;
        for (double d : initial_state_row(mc, index)) os << ',' << nlohmann::json(d).dump();
        for (const auto& c : cols) os << ',' << (t.contains(c) && i < t[c].size() ? csv_field(t[c][i]) : std::string());
        os << '\n';
      }
    }
  });
  std::vector<std::string> all = {"configuration", "controller", "index"};
  for (const char* c : kInitialStateColumns) all.push_back(c);
  all.insert(all.end(), cols.begin(), cols.end());
  write_units_sidecar(csv_path, all);
  std::fprintf(stderr, "wrote %s (%zu rows: %zu configurations, %zu columns)\n",
               io::is_stdout_path(csv_path) ? "standard output" : csv_path.c_str(), rows, list.size(), all.size());
  return 0;
}

/// `quadsim export REPORT --csv FILE`: the report's per-run table, one row per run, with the run's
/// initial state (recomputed from the report's config and seed: the sampler is counter-based).
int cmd_export(const std::string& report_path, const std::string& csv_path) {
  const nlohmann::json rep = read_json_file(report_path);
  check_report_path(csv_path, "--csv");
  probe_writable(csv_path, "--csv");
  if (rep.value("schema", "") == "quadsim.sweep/1") {  // one row per point
    io::write_file_atomic(csv_path, [&](std::ostream& os) { write_sweep_csv(os, rep); });
    std::fprintf(stderr, "wrote %s (%zu points)\n", io::is_stdout_path(csv_path) ? "standard output" : csv_path.c_str(),
                 rep["points"].size());
    return 0;
  }
  if (rep.value("schema", "") == "quadsim.compare/1") return export_compare(rep, report_path, csv_path);
  const montecarlo::MonteCarloConfig mc = study_of_report(rep, report_path).mc;
  const nlohmann::json& t = rep.at("runs");
  std::vector<std::string> cols;
  for (const auto& [name, col] : t.items())
    if (name != "index") cols.push_back(name);
  const std::size_t rows = t.at("index").size();
  io::write_file_atomic(csv_path, [&](std::ostream& os) {
    os << "index";
    for (const char* c : kInitialStateColumns) os << ',' << c;
    for (const auto& c : cols) os << ',' << c;
    os << '\n';
    for (std::size_t i = 0; i < rows; ++i) {
      const std::uint64_t index = t["index"][i].get<std::uint64_t>();
      os << index;
      for (double d : initial_state_row(mc, index)) os << ',' << nlohmann::json(d).dump();
      for (const auto& c : cols) os << ',' << csv_field(t[c][i]);
      os << '\n';
    }
  });
  std::vector<std::string> all = {"index"};
  for (const char* c : kInitialStateColumns) all.push_back(c);
  all.insert(all.end(), cols.begin(), cols.end());
  write_units_sidecar(csv_path, all);
  std::fprintf(stderr, "wrote %s (%zu runs, %zu columns)\n", io::is_stdout_path(csv_path) ? "standard output" : csv_path.c_str(),
               rows, cols.size() + 14);
  return 0;
}

}  // namespace

Command add_export(CLI::App& app) {
  auto in = std::make_shared<std::string>(), csv = std::make_shared<std::string>();
  CLI::App* exp = app.add_subcommand("export", "Write a Monte-Carlo report's per-run table as CSV, one row per run with its\n"
                                               "initial state; a sweep report (quadsim.sweep/1): one row per point. Per run:\n"
                                               "initial state (x0..wz0: position [m], velocity [m/s], q_WB [w,x,y,z],\n"
                                               "body rate [rad/s]); empty fields are null (NaN), claim_* are true/false/empty\n"
                                               "(= not judged). A compare report (quadsim.compare/1): one row per configuration\n"
                                               "and start, its name and controller first. For pandas: pd.read_csv(FILE).\n"
                                               "Example: quadsim export out/montecarlo.json --csv out/runs.csv");
  exp->add_option("report", *in, "A quadsim.montecarlo/2, quadsim.sweep/1 or quadsim.compare/1 report")->required()->type_name("REPORT");
  exp->add_option("--csv", *csv, "CSV file to write (atomically; - = stdout; a device, FIFO\n"
                                "or symlink target is written, never replaced: docs/outputs_paths.md)")->required()->type_name("FILE");
  return {exp, [in, csv] { return cmd_export(*in, *csv); }};
}

}  // namespace quadsim::cli
