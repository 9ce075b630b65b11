// `quadsim config list | show | validate`: the shipped configs, a config with every default filled in,
// and a check without flying.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common.hpp"
#include "quadsim/model/vehicle_limits.hpp"
#include "table.hpp"

namespace quadsim::cli {
namespace {

namespace fs = std::filesystem;

/// FILE as given if it exists, else NAME or NAME.json in the shipped configs folder.
std::string resolve_config(const std::string& what) {
  std::error_code ec;
  if (fs::exists(what, ec)) return what;
  const std::string p = shipped_config_path(what);
  if (p != what) return p;
  throw io::ConfigError("", what + ": no such file, and no shipped config of that name (see quadsim config list)");
}

/// `text` in lines of at most `width` characters (words kept whole), each after `indent`.
std::string wrapped(const std::string& text, const std::string& indent, std::size_t width) {
  std::string out, line, word;
  std::istringstream in(text);
  while (in >> word) {
    if (!line.empty() && line.size() + 1 + word.size() > width) {
      out += indent + line + "\n";
      line.clear();
    }
    line += (line.empty() ? "" : " ") + word;
  }
  if (!line.empty()) out += indent + line + "\n";
  return out.empty() ? indent + "(no description)\n" : out;
}

int cmd_list(bool full) {
  const fs::path dir = shipped_config_dir();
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
    const bool study = doc.is_object() && doc.contains("montecarlo");
    if (full) {  // --long: each config's whole description, under its name
      std::cout << "\n" << fs::relative(f, dir).replace_extension().string() << " (" << (study ? "study" : "flight")
                << ")\n" << wrapped(d, "  ", 100);
      continue;
    }
    if (d.size() > 110) d = d.substr(0, d.find_last_of(' ', 107)) + " ... (config list --long)";
    t.add({fs::relative(f, dir).replace_extension().string(), study ? "study" : "flight", d});
  }
  if (!full) t.print(std::cout);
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
    // The description is kept, whole, so that `config show NAME > mine.json` carries it.
    if (doc.is_object() && doc.contains("description") && doc["description"].is_string())
      j["description"] = doc["description"];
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

/// Checks one config as run would and prints that it is valid; throws its first error.
void validate_one(const std::string& what) {
  const std::string path = resolve_config(what);
  const io::Config config = load(path);  // as run: includes, --set, the montecarlo section
  make_model(config, path);              // and what only the model checks (certificate, lyapunov_Q)
  const nlohmann::json j = io::to_json(config);
  std::cout << path << ": valid (" << j["controller"]["type"].get<std::string>() << " controller, "
            << j["simulation"]["integrator"]["type"].get<std::string>() << " integrator, "
            << j["simulation"]["duration"].dump() << " s)\n";
  std::cout << "  vehicle: " << vehicle_line(config.vehicle) << '\n';
}

/// Every file is checked, each bad one reported on stderr; exit 2 if any is bad.
int cmd_validate(const std::vector<std::string>& files) {
  std::size_t bad = 0;
  for (const auto& what : files) {
    try {
      validate_one(what);
    } catch (const io::ConfigError& e) {
      std::cout.flush();
      std::cerr << "error: " << e.what() << '\n';
      ++bad;
    }
  }
  if (bad && files.size() > 1) std::cerr << bad << " of " << files.size() << " configs are not valid\n";
  return bad ? kExitUsage : kExitOk;
}

}  // namespace

Command add_config(CLI::App& app) {
  CLI::App* cfg = app.add_subcommand("config", "The shipped configurations and config checks:\n"
                                               "  quadsim config list [--long]    the shipped configs with their descriptions\n"
                                               "  quadsim config show FILE|NAME   the resolved config, every default filled in\n"
                                               "  quadsim config validate FILE... check without flying (exit 0 valid, 2 not)");
  cfg->require_subcommand(1);
  CLI::App* list = cfg->add_subcommand("list", "The shipped configs (configs/*.json) with their descriptions (cut\n"
                                               "to one line; --long: the whole text)");
  auto long_list = std::make_shared<bool>(false);
  list->add_flag("-l,--long", *long_list, "Each config's whole description");
  auto show_arg = std::make_shared<std::string>();
  CLI::App* show = cfg->add_subcommand("show", "Print the resolved config (includes read, --set applied, defaults filled in,\n"
                                               "the description kept whole)");
  show->add_option("config", *show_arg, "A config file, or the NAME of a shipped one (quadsim config list)")
      ->required()->type_name("FILE|NAME");
  add_set_option(*show);
  auto validate_args = std::make_shared<std::vector<std::string>>();
  CLI::App* validate = cfg->add_subcommand("validate", "Check configs as run and montecarlo would, without flying; print\n"
                                                       "what each is or its first error (naming the file and field);\n"
                                                       "every file is checked; exit 2 if any is not valid");
  validate->add_option("configs", *validate_args, "Config files or shipped NAMEs")->required()->type_name("FILE");
  add_set_option(*validate);
  return {cfg, [list, show, validate, show_arg, validate_args, long_list] {
            if (*list) return cmd_list(*long_list);
            if (*show) return cmd_show(*show_arg);
            if (*validate) return cmd_validate(*validate_args);
            return kExitUsage;
          }};
}

}  // namespace quadsim::cli
