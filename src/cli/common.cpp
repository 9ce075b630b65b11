// Shared pieces of the subcommands (common.hpp).
#include "common.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "quadsim/io/output.hpp"

namespace quadsim::cli {

std::optional<std::uint64_t> decimal(const std::string& text) {
  if (text.empty()) return std::nullopt;
  for (char ch : text)
    if (ch < '0' || ch > '9') return std::nullopt;
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v, 10);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return v;
}

std::uint64_t numeric_option(const std::string& option, const std::string& text, std::uint64_t lo, std::uint64_t hi) {
  const std::optional<std::uint64_t> v = decimal(text);
  if (!v || *v < lo || *v > hi)
    throw io::ConfigError(option, "must be a decimal integer in [" + std::to_string(lo) + ", " +
                                               std::to_string(hi) + "] (got \"" + text + "\")");
  return *v;
}

void take_exact_seed(const nlohmann::json& doc, montecarlo::MonteCarloConfig& mc) {
  if (!doc.is_object() || !doc.contains("montecarlo") || !doc["montecarlo"].is_object()) return;
  const nlohmann::json& m = doc["montecarlo"];
  if (!m.contains("seed")) return;
  const nlohmann::json& s = m["seed"];
  if (s.is_number_unsigned() || (s.is_number_integer() && s.get<std::int64_t>() >= 0)) {
    const std::uint64_t seed = s.get<std::uint64_t>();
    if (seed > kMaxSeed)
      throw io::ConfigError("montecarlo.seed", "must be in [0, " + std::to_string(kMaxSeed) + "] (got " +
                                                            std::to_string(seed) + ")");
    mc.seed = seed;
  }
}

std::string shell_word(const std::string& w) {
  bool safe = !w.empty();
  for (char ch : w)
    safe = safe && (std::isalnum(static_cast<unsigned char>(ch)) || std::string("_./-+=:,@%").find(ch) != std::string::npos);
  if (safe) return w;
  std::string q = "'";
  for (char ch : w) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

void fill_replay_commands(nlohmann::json& rep, const std::string& report_path) {
  if (!rep.contains("worst_runs") || !rep["worst_runs"].is_object()) return;
  for (auto& [claim, list] : rep["worst_runs"].items()) {
    (void)claim;
    if (!list.is_array()) continue;
    for (auto& item : list) {
      if (!item.is_object() || !item.contains("replay") || !item["replay"].is_string()) continue;
      const std::string dir = item.contains("index") && item["index"].is_number_integer()
                                  ? "out/run_" + std::to_string(item["index"].get<std::uint64_t>())
                                  : "out/replay";
      std::string cmd, word;
      std::istringstream in(item["replay"].get<std::string>());
      while (in >> word) {
        if (word == "REPORT") word = shell_word(report_path);
        else if (word == "DIR") word = shell_word(dir);
        cmd += (cmd.empty() ? "" : " ") + word;
      }
      item["replay"] = cmd;
    }
  }
}

void check_report_path(const std::string& path, const std::string& option) {
  if (path.empty()) throw io::ConfigError(option, "must name a report file (got \"\")");
  if (io::is_stdout_path(path)) return;  // standard output (even with a folder named "-" here)
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw io::ConfigError(option, "\"" + path + "\" is a directory; give a file name, e.g. " +
                                      (std::filesystem::path(path) / "montecarlo.json").string());
  try {
    io::resolve_output_path(path);  // a symlink loop
  } catch (const io::OutputError& e) {
    throw io::ConfigError(option, e.what());
  }
}

std::ostream& table_stream(const std::string& report_path) {
  return io::writes_to_stdout(report_path) ? std::cerr : std::cout;
}

std::vector<std::string>& overrides() {
  static std::vector<std::string> list;
  return list;
}

void add_set_option(CLI::App& command) {
  command
      .add_option("--set", overrides(),
                  "Override one config value, key.path=VALUE (VALUE as JSON; repeatable; validated like\n"
                  "the file and recorded in the resolved config), e.g. --set controller.k_q=2 --set controller.K_v[2]=3")
      ->type_name("KEY=VALUE");
}

void apply_overrides(nlohmann::json& doc) {
  for (const std::string& o : overrides()) {
    const std::size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw io::ConfigError("--set", "must be key.path=value, e.g. controller.k_q=2.0 (got \"" + o + "\")");
    const std::string path = o.substr(0, eq), text = o.substr(eq + 1);
    nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) value = text;
    nlohmann::json* cur = &doc;
    std::size_t i = 0;
    while (i < path.size()) {
      if (path[i] == '.') { ++i; continue; }
      if (path[i] == '[') {
        const std::size_t close = path.find(']', i);
        const std::optional<std::uint64_t> k = close == std::string::npos ? std::nullopt : decimal(path.substr(i + 1, close - i - 1));
        if (!k || !cur->is_array() || *k >= cur->size())
          throw io::ConfigError("--set", "bad array index in \"" + path + "\" (the value there must be an array "
                                                  "and the index a decimal integer within it)");
        cur = &(*cur)[static_cast<std::size_t>(*k)];
        i = close + 1;
        continue;
      }
      const std::size_t end = path.find_first_of(".[", i);
      const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
      if (cur->is_null()) *cur = nlohmann::json::object();
      if (!cur->is_object())
        throw io::ConfigError("--set", "\"" + path + "\": \"" + key + "\" is inside a value that is not an object");
      cur = &(*cur)[key];
      i = end == std::string::npos ? path.size() : end;
    }
    *cur = value;
  }
}

io::Config load(const std::string& path) {
  try {
    nlohmann::json doc = io::load_config_document(path);
    apply_overrides(doc);
    io::Config config = io::parse_config(doc, path);
    if (doc.is_object() && doc.contains("montecarlo"))
      io::parse_montecarlo(doc, config.simulation.divergence);
    return config;
  } catch (const io::ConfigError& e) {
    throw e.with_source(path);
  }
}

std::shared_ptr<const verify::CheckedModel> make_model(const io::Config& config, const std::string& source) {
  try {
    return std::make_shared<const verify::CheckedModel>(config, config.checks);
  } catch (const io::ConfigError& e) {
    throw e.with_source(source);
  }
}

nlohmann::json read_config_document(const std::string& path) {
  try {
    return io::load_config_document(path);
  } catch (const io::ConfigError& e) {
    throw e.with_source(path);
  }
}

void probe_writable(const std::string& path, const std::string& option) {
  io::OutputTarget t;
  try {
    t = io::resolve_output_path(path);
  } catch (const io::OutputError& e) {
    throw io::ConfigError(option, e.what());
  }
  if (t.kind == io::OutputTarget::Kind::Descriptor) {  // "-", /dev/stdout: the descriptor must be open
    if (::fcntl(t.fd, F_GETFD) < 0)
      throw io::ConfigError(option, "cannot write " + path + ": descriptor " + std::to_string(t.fd) + " is not open");
    return;
  }
  if (t.kind == io::OutputTarget::Kind::Stream) {  // a device or FIFO: never probed by opening (a FIFO would block)
    if (::access(t.path.c_str(), W_OK) != 0)
      throw io::ConfigError(option, "cannot write " + path + ": " + std::strerror(errno) + "; nothing was flown");
    return;
  }
  // The folder of the (resolved) file is created if missing, as `run -o DIR` does (README commands write to out/...).
  const std::filesystem::path parent = std::filesystem::path(t.path).parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::exists(parent, ec)) {
    std::filesystem::create_directories(parent, ec);
    if (ec) throw io::ConfigError(option, "cannot create the folder " + parent.string() + " for " + path + ": " + ec.message());
  }
  const std::string probe = t.path + ".probe." + std::to_string(::getpid());
  std::FILE* f = std::fopen(probe.c_str(), "w");
  if (!f) throw io::ConfigError(option, "cannot write " + path + ": " + std::strerror(errno) + "; nothing was flown");
  std::fclose(f);
  std::remove(probe.c_str());
}

nlohmann::json read_json_file(const std::string& path) {
  try {
    return io::parse_json_text(io::read_text_file(path));
  } catch (const io::ConfigError& e) {
    throw e.with_source(path);
  }
}

ReportStudy study_of_report(const nlohmann::json& rep, const std::string& report_path) {
  const std::string schema = rep.is_object() && rep.contains("schema") && rep["schema"].is_string()
                                 ? rep["schema"].get<std::string>() : "";
  if (schema != "quadsim.montecarlo/2")
    throw io::ConfigError("", report_path + ": not a quadsim.montecarlo/2 report" +
                                  (schema.empty() ? std::string() : " (schema \"" + schema + "\")"));
  ReportStudy s;
  try {
    s.config = io::parse_config(rep.at("config"), report_path);
    s.mc = io::parse_montecarlo(rep.at("config"), s.config.simulation.divergence);
    take_exact_seed(rep.at("config"), s.mc);
  } catch (const io::ConfigError& e) {
    throw e.with_source(report_path);
  } catch (const nlohmann::json::exception& e) {
    throw io::ConfigError("", report_path + ": not a complete quadsim.montecarlo/2 report (" + e.what() + ")");
  }
  return s;
}

std::atomic<bool>& stop_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}

namespace {
extern "C" void on_signal(int) {
  if (stop_flag().exchange(true)) _exit(kExitInterrupted);  // second signal: at once (_exit is async-signal-safe)
}
}  // namespace

void install_interrupt_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

}  // namespace quadsim::cli
