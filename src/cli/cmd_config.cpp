// `quadsim config list | show | validate`: the shipped configs, a config with every default filled in,
// and a check without flying.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common.hpp"
#include "quadsim/model/vehicle_limits.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

namespace fs = std::filesystem;

/// The shipped configs folder: $QUADSIM_CONFIG_DIR, ./configs, the executable's ../configs (an
/// installed or build tree), then the source tree this binary was built from.
fs::path config_dir() {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("QUADSIM_CONFIG_DIR")) candidates.emplace_back(env);
  candidates.emplace_back("configs");
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / "../configs");
    candidates.push_back(exe.parent_path() / "../../configs");
  }
#ifdef QUADSIM_SOURCE_CONFIGS
  candidates.emplace_back(QUADSIM_SOURCE_CONFIGS);
#endif
  for (const auto& c : candidates)
    if (fs::is_directory(c, ec) && fs::exists(c / "montecarlo_default.json", ec)) return c.lexically_normal();
  throw io::ConfigError("", "cannot find the shipped configs folder (looked in $QUADSIM_CONFIG_DIR, ./configs and "
                            "beside the executable); set QUADSIM_CONFIG_DIR");
}

/// FILE as given if it exists, else NAME or NAME.json in the shipped configs folder.
std::string resolve_config(const std::string& what) {
  std::error_code ec;
  if (fs::exists(what, ec)) return what;
  const fs::path dir = config_dir();
  for (const fs::path& p : {dir / what, dir / (what + ".json")})
    if (fs::is_regular_file(p, ec)) return p.string();
  throw io::ConfigError("", what + ": no such file, and no shipped config of that name (see quadsim config list)");
}

int cmd_list() {
  const fs::path dir = config_dir();
  // configs/*.json and one level of study folders (compare/), not the schema or the vehicles.
  std::vector<fs::path> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const fs::path rel = fs::relative(e.path(), dir);
    const std::string top = rel.begin()->string();
    if (e.is_regular_file() && e.path().extension() == ".json" && top != "schema" && top != "vehicles" &&
        std::distance(rel.begin(), rel.end()) <= 2)
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  std::cout << "shipped configs in " << dir.string() << " (quadsim config show NAME; vehicles in " << (dir / "vehicles").string()
            << "):\n";
  TextTable t({"name", "kind", "description"});
  for (const auto& f : files) {
    nlohmann::json doc;
    try {
      doc = read_json_file(f.string());
    } catch (const io::ConfigError& e) {
      t.add({fs::relative(f, dir).replace_extension().string(), "unreadable", e.what()});
      continue;
    }
    std::string d = doc.is_object() && doc.contains("description") && doc["description"].is_string()
                        ? doc["description"].get<std::string>() : "";
    if (d.size() > 110) d = d.substr(0, d.find_last_of(' ', 107)) + " ...";
    const bool study = doc.is_object() && doc.contains("montecarlo");
    t.add({fs::relative(f, dir).replace_extension().string(), study ? "study" : "flight", d});
  }
  t.print(std::cout);
  return kExitOk;
}

/// The config as quadsim resolves it: includes read, overrides applied, every default filled in; the
/// montecarlo section with its defaults when the file has one.
nlohmann::json resolved(const std::string& path) {
  nlohmann::json doc = read_config_document(path);
  apply_overrides(doc);
  io::Config config;
  try {
    config = io::parse_config(doc, path);
    nlohmann::json j = io::to_json(config);
    if (doc.is_object() && doc.contains("montecarlo"))
      j["montecarlo"] = montecarlo::to_json(io::parse_montecarlo(doc, config.simulation.divergence));
    return j;
  } catch (const io::ConfigError& e) {
    throw e.with_source(path);
  }
}

int cmd_show(const std::string& what) {
  std::cout << resolved(resolve_config(what)).dump(2) << '\n';
  return kExitOk;
}

/// Hover rotor speed and thrust-to-weight of a vehicle, for people (model/vehicle_limits.hpp).
std::string vehicle_line(const model::VehicleParams& v) {
  char b[200];
  if (v.max_rotor_speed > 0)
    std::snprintf(b, sizeof b, "hover rotor speed %.4g rad/s, max_rotor_speed %.4g rad/s, thrust-to-weight %.3g",
                  v.hover_rotor_speed(), v.max_rotor_speed, model::thrust_to_weight(v));
  else
    std::snprintf(b, sizeof b, "hover rotor speed %.4g rad/s, no max_rotor_speed (thrust-to-weight not bounded)",
                  v.hover_rotor_speed());
  return b;
}

int cmd_validate(const std::vector<std::string>& files) {
  for (const auto& what : files) {
    const std::string path = resolve_config(what);
    const io::Config config = load(path);  // as run: includes, --set, the montecarlo section
    make_model(config, path);              // and what only the model checks (certificate, lyapunov_Q)
    const nlohmann::json j = io::to_json(config);
    std::cout << path << ": valid (" << j["controller"]["type"].get<std::string>() << " controller, "
              << j["simulation"]["integrator"]["type"].get<std::string>() << " integrator, "
              << j["simulation"]["duration"].dump() << " s)\n";
    std::cout << "  vehicle: " << vehicle_line(config.vehicle) << '\n';
  }
  return kExitOk;
}

}  // namespace

Command add_config(CLI::App& app) {
  CLI::App* cfg = app.add_subcommand("config", "The shipped configurations and config checks:\n"
                                               "  quadsim config list             the shipped configs with their descriptions\n"
                                               "  quadsim config show FILE|NAME   the resolved config, every default filled in\n"
                                               "  quadsim config validate FILE... check without flying (exit 0 valid, 2 not)");
  cfg->require_subcommand(1);
  CLI::App* list = cfg->add_subcommand("list", "The shipped configs (configs/*.json) with their descriptions");
  auto show_arg = std::make_shared<std::string>();
  CLI::App* show = cfg->add_subcommand("show", "Print the resolved config (includes read, --set applied, defaults filled in)");
  show->add_option("config", *show_arg, "A config file, or the NAME of a shipped one (quadsim config list)")
      ->required()->type_name("FILE|NAME");
  add_set_option(*show);
  auto validate_args = std::make_shared<std::vector<std::string>>();
  CLI::App* validate = cfg->add_subcommand("validate", "Check configs as run and montecarlo would, without flying; print\n"
                                                       "what each is or the first error (naming the file and field)");
  validate->add_option("configs", *validate_args, "Config files or shipped NAMEs")->required()->type_name("FILE");
  add_set_option(*validate);
  return {cfg, [list, show, validate, show_arg, validate_args] {
            if (*list) return cmd_list();
            if (*show) return cmd_show(*show_arg);
            if (*validate) return cmd_validate(*validate_args);
            return kExitUsage;
          }};
}

}  // namespace quadsim::cli
