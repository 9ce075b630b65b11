// Shared pieces of the subcommands (common.hpp).
#include "common.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <algorithm>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "quadsim/io/output.hpp"
#include "quadsim/io/replay.hpp"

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

std::string canonical_claim(const std::string& name) {
  for (const auto& a : kClaimAliases)
    if (name == a[0]) return a[1];
  return name;
}

std::string claim_alias_help() {
  std::string s;
  for (const auto& a : kClaimAliases) s += (s.empty() ? "" : ", ") + std::string(a[0]) + " = " + a[1];
  return "short names: " + s;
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

namespace {
/// Refuses a key path with an empty key: "vehicle..mass", ".mass", "mass.", "a.[0]".
void check_override_path(const std::string& path, const std::string& whole) {
  const bool empty_key = path.front() == '.' || path.back() == '.' || path.find("..") != std::string::npos ||
                         path.find(".[") != std::string::npos || path.front() == '[';
  if (empty_key)
    throw io::ConfigError("--set", "\"" + path + "\" has an empty key (keys are separated by single dots, e.g. "
                                   "vehicle.mass=3 or controller.K_v[1]=2; got \"" + whole + "\")");
}

/// The value of an override: JSON when it parses as JSON (1e-9, [1,2], {"a":1}, "text"), else the text
/// as a string; a number too large for a double (1e999) is refused, naming the key.
nlohmann::json override_value(const std::string& path, const std::string& text) {
  try {
    return io::parse_json_text(text);
  } catch (const io::ConfigError& e) {
    if (e.rule().find("overflows a double") != std::string::npos)
      throw io::ConfigError("--set", path + ": " + text + " overflows a double (finite numbers are at most 1.8e308 "
                                     "in magnitude)");
    if (e.rule().find("duplicate key") != std::string::npos || e.rule().find("is not JSON; use null") != std::string::npos)
      throw io::ConfigError("--set", path + ": " + e.what());
  }
  return text;  // not JSON: a string
}
}  // namespace

void apply_overrides(nlohmann::json& doc) {
  for (const std::string& o : overrides()) apply_assignment(doc, o);
}

void apply_assignment(nlohmann::json& doc, const std::string& o) {
  {
    const std::size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0)
      throw io::ConfigError("--set", "must be key.path=value, e.g. controller.k_q=2.0 (got \"" + o + "\")");
    const std::string path = o.substr(0, eq), text = o.substr(eq + 1);
    check_override_path(path, o);
    nlohmann::json value = override_value(path, text);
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

namespace {
/// The largest Kang gain in magnitude, as "controller.K_v[0] = 1e+300".
std::string largest_gain(const control::KangParams& k) {
  std::string name;
  double big = -1.0;
  auto consider = [&](const std::string& n, double v) {
    if (!(std::abs(v) <= big)) {
      big = std::abs(v);
      name = n + " = " + io::format_number(v);
    }
  };
  for (int i = 0; i < 3; ++i) {
    consider("controller.K_v[" + std::to_string(i) + "]", k.K_v[i]);
    consider("controller.K_x[" + std::to_string(i) + "]", k.K_x[i]);
    consider("controller.K_i[" + std::to_string(i) + "]", k.K_i[i]);
    consider("controller.K_omega[" + std::to_string(i) + "]", k.K_omega[i]);
  }
  consider("controller.k_q", k.k_q);
  consider("controller.lambda_q", k.lambda_q);
  consider("controller.lambda_u", k.lambda_u);
  return name;
}
}  // namespace

std::shared_ptr<const verify::CheckedModel> make_model(const io::Config& config, const std::string& source) {
  try {
    return std::make_shared<const verify::CheckedModel>(config, config.checks);
  } catch (const io::ConfigError& e) {
    // The certificate's Lyapunov solve fails for gains whose error dynamics are too ill-conditioned;
    // with the default Q (the identity) the gains are the cause, so they are named.
    const Eigen::MatrixXd& Q = config.checks.lyapunov_Q;
    const bool default_q = Q.size() == 0 || (Q.size() == 1 && Q(0, 0) == 1.0) || Q.isIdentity(0.0);
    if (e.path() == "checks.lyapunov_Q" && default_q && e.rule().find("must be") != 0)
      throw io::ConfigError("controller", "the certificate cannot be computed for these gains (" + e.rule() +
                                              "; checks.lyapunov_Q is the identity): the largest gain is " +
                                              largest_gain(config.controller.kang) + "; use gains of ordinary size")
          .with_source(source);
    throw e.with_source(source);
  }
}

std::filesystem::path shipped_config_dir() {
  namespace fs = std::filesystem;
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

std::string shipped_config_path(const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (what.empty() || fs::exists(what, ec)) return what;
  fs::path dir;
  try {
    dir = shipped_config_dir();
  } catch (const io::ConfigError&) {
    return what;
  }
  // A name (tilt170_dt, compare/kang), or a path the README gives from the repository root
  // (configs/tilt30_recovery.json) typed elsewhere.
  std::string rel = what;
  if (rel.rfind("configs/", 0) == 0) rel = rel.substr(8);
  for (const fs::path& p : {dir / rel, dir / (rel + ".json")})
    if (fs::is_regular_file(p, ec)) return p.string();
  return what;
}

namespace {
/// load_config_document, with a hint when a relative vehicle include is missing (a config copied
/// away from configs/ loses the vehicles/ folder beside it).
nlohmann::json config_document(const std::string& path) {
  try {
    return io::load_config_document(path);
  } catch (const io::ConfigError& e) {
    if (e.path() != "vehicle" || e.rule().rfind("included file", 0) != 0) throw;
    throw io::ConfigError("vehicle", e.rule() + " (a relative include is read from the config's own folder; for a "
                                     "copy with the vehicle written in, use: quadsim config show NAME > mine.json)");
  }
}
}  // namespace

nlohmann::json read_config_document(const std::string& given) {
  const std::string path = shipped_config_path(given);
  try {
    return config_document(path);
  } catch (const io::ConfigError& e) {
    throw e.with_source(path);
  }
}

io::Config load(const std::string& given) {
  const std::string path = shipped_config_path(given);
  try {
    nlohmann::json doc = config_document(path);
    apply_overrides(doc);
    io::Config config = io::parse_config(doc, path);
    if (doc.is_object() && doc.contains("montecarlo"))
      io::parse_montecarlo(doc, config.simulation.divergence);
    return config;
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

namespace {
bool g_embedded = false;
}  // namespace

void set_embedded(bool embedded) { g_embedded = embedded; }

void install_interrupt_handlers() {
  if (g_embedded) return;  // the embedding process keeps its own handlers and sets stop_flag()
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

double real_option(const std::string& option, const std::string& text, double lo, double hi, const char* range) {
  const char* b = text.c_str();
  char* e = nullptr;
  errno = 0;
  const double x = std::strtod(b, &e);
  const bool starts_ok = !text.empty() && (std::isdigit(static_cast<unsigned char>(text[0])) || text[0] == '.');
  if (!starts_ok || e != b + text.size() || errno != 0 || !std::isfinite(x) || !(x > lo && x <= hi))
    throw io::ConfigError(option, std::string("must be a number in ") + range + " (got \"" + text + "\")");
  return x;
}

std::pair<std::uint64_t, std::uint64_t> parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  const std::optional<std::uint64_t> k = slash == std::string::npos ? std::nullopt : decimal(text.substr(0, slash));
  const std::optional<std::uint64_t> m = slash == std::string::npos ? std::nullopt : decimal(text.substr(slash + 1));
  if (!k || !m || *k < 1 || *k > *m || *m > kMaxRuns)
    throw io::ConfigError("--shard", "must be K/M, decimal integers with 1 <= K <= M <= " + std::to_string(kMaxRuns) +
                                         " (got \"" + text + "\")");
  return {*k - 1, *m};
}

}  // namespace quadsim::cli
