// The CLI tests' sandbox: a fresh temporary working directory with a small, fast study (small.json)
// and its failing twin (fails.json), and a runner that captures exit code, stdout and stderr.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "quadsim/io/montecarlo_config.hpp"
#include "quadsim//montecarlo/batch.hpp"

namespace quadsim_test_cli {

namespace fs = std::filesystem;
using nlohmann::json;


inline const std::string kBin = QUADSIM_BINARY;

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct Result {
  int code = -1;
  std::string out, err;
};

/// A fresh working directory with a small study (the default config, 1 s flights on RK4).
class Sandbox {
 public:
  Sandbox() {
    char t[] = "/tmp/quadsim_cli_XXXXXX";
    dir_ = mkdtemp(t);
    json doc = json::parse(quadsim::io::default_config_text());
    doc["simulation"]["duration"] = 1.0;
    doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
    doc["montecarlo"]["n"] = 6;
    std::ofstream(dir_ / "small.json") << doc.dump(2);
    // The same study with a convergence threshold no flight can meet: its verdict is "fails".
    doc["checks"]["converged_position"] = 1e-12;
    std::ofstream(dir_ / "fails.json") << doc.dump(2);
  }
  ~Sandbox() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  const fs::path& dir() const { return dir_; }
  fs::path path(const std::string& name) const { return dir_ / name; }
  bool exists(const std::string& name) const { return fs::exists(dir_ / name); }
  json load(const std::string& name) const { return json::parse(slurp(dir_ / name)); }

  /// Runs `quadsim ARGS` (ARGS is shell text) in the sandbox.
  Result quadsim(const std::string& args) const { return shell(quote(kBin) + " " + args); }
  Result shell(const std::string& command) const {
    const std::string cmd = "cd " + quote(dir_.string()) + " && " + command + " >" + quote((dir_ / "stdout.txt").string()) +
                            " 2>" + quote((dir_ / "stderr.txt").string());
    const int status = std::system(cmd.c_str());
    Result r;
    r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    r.out = slurp(dir_ / "stdout.txt");
    r.err = slurp(dir_ / "stderr.txt");
    return r;
  }

 private:
  fs::path dir_;
};

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

/// A report without what may differ between equal studies: timing, provenance, replay commands.
inline json comparable(json r) {
  r.erase("timing");
  r.erase("provenance");
  if (r.contains("worst_runs"))
    for (auto& item : r["worst_runs"].items())
      for (auto& run : item.value()) run.erase("replay");
  return r;
}

/// The partial report an interrupt leaves, cut from a complete one: complete = false and, in every
/// column of the per-run table, only the runs whose index `keep` accepts.
template <class Keep>
json cut_report(json r, Keep keep) {
  r["complete"] = false;
  for (auto& item : r["runs"].items()) {
    json kept = json::array();
    for (std::size_t i = 0; i < item.value().size(); ++i)
      if (keep(i)) kept.push_back(item.value()[i]);
    item.value() = kept;
  }
  return r;
}

}  // namespace quadsim_test_cli
