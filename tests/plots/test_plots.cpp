// Issue 6 ("Pictures"): the plotting tools tools/plot_run.py and tools/plot_montecarlo.py render.
//
// Each case runs the real scripts with Debian's /usr/bin/python3 and checks that the exit code is right and that a
// non-empty file starting with the 8-byte PNG signature was written. A broken script (syntax error, exception,
// wrong exit code, nothing written) fails the test.
//
// If /usr/bin/python3 cannot import matplotlib (the set-up script tools/setup.sh installs python3-matplotlib, so CI
// has it), every case emits a Catch2 WARN saying so and passes without checking anything.
#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kPython = "/usr/bin/python3";
const std::string kSource = QUADSIM_SOURCE_DIR;
const std::string kQuadsim = QUADSIM_BINARY;

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

/// Run a shell command with stdout+stderr appended to `log`; return its exit code (-1 if it did not exit).
int run(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " >>" + quote(log.string()) + " 2>&1").c_str());
  return (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// True if `p` is a file of more than 1 kB that starts with the PNG signature.
bool is_png(const fs::path& p) {
  static const std::array<unsigned char, 8> sig = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!fs::is_regular_file(p) || fs::file_size(p) < 1024) return false;
  const std::string bytes = slurp(p);
  for (std::size_t i = 0; i < sig.size(); ++i)
    if (static_cast<unsigned char>(bytes[i]) != sig[i]) return false;
  return true;
}

bool matplotlib_available() {
  static const bool ok = std::system((kPython + " -c 'import matplotlib, numpy' >/dev/null 2>&1").c_str()) == 0;
  return ok;
}

/// A fresh temporary directory, removed when the test case ends.
struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    static int counter = 0;
    path = fs::temp_directory_path() /
           ("quadsim_test_plots_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string script(const std::string& name) { return quote(kPython) + " " + quote(kSource + "/tools/" + name); }

/// A small report in the "quadsim.montecarlo/2" schema covering every outcome class, inside and outside the
/// assumptions, and null decay rates / convergence times.
json synthetic_report() {
  json runs = {{"index", json::array()},           {"tilt0_deg", json::array()},   {"body_rate0", json::array()},
               {"speed0", json::array()},          {"status", json::array()},      {"inside_assumptions", json::array()},
               {"all_claims_hold", json::array()}, {"failed_claims", json::array()}, {"min_ud_norm", json::array()},
               {"min_qtilde0", json::array()},     {"decay_rate", json::array()},  {"convergence_time", json::array()}};
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double tilt = 7.5 * i;
    const bool inside = tilt < 90.0;
    const char* status = (i == 5) ? "diverged" : (i == 17) ? "solver_failure" : (i == 20) ? "controller_failure" : "ok";
    const bool ok = std::string(status) == "ok";
    const bool holds = ok && !(i == 19 || i == 22);
    runs["index"].push_back(i);
    runs["tilt0_deg"].push_back(tilt);
    runs["body_rate0"].push_back(0.4 * (i % 7));
    runs["speed0"].push_back(0.25 * (i % 5));
    runs["status"].push_back(status);
    runs["inside_assumptions"].push_back(inside);
    runs["all_claims_hold"].push_back(holds);
    runs["failed_claims"].push_back(holds ? "" : ok ? "ud_bounded_away_from_zero,exponential_decay" : "");
    runs["min_ud_norm"].push_back(9.8 - 0.05 * tilt);
    runs["min_qtilde0"].push_back(1.0 - tilt / 200.0);
    runs["decay_rate"].push_back(ok ? json(1.5 - 0.004 * tilt) : json(nullptr));
    runs["convergence_time"].push_back(ok ? json(2.0 + 0.01 * tilt) : json(nullptr));
  }
  return {{"schema", "quadsim.montecarlo/2"},
          {"n", n},
          {"seed", 1},
          {"complete", true},
          {"config", {{"checks", {{"min_ud_norm", 0.5}, {"min_qtilde0", 0.05}, {"min_decay_rate", 0.8}}}}},
          {"claims",
           {{"ud_bounded_away_from_zero",
             {{"holds_all", 20}, {"fraction_all", 20.0 / 24}, {"holds_inside", 12}, {"fraction_inside", 1.0},
              {"inside", 12}}}}},
          {"runs", runs}};
}

}  // namespace

TEST_CASE("plot_run.py renders a 30 deg tilt recovery flight to PNG", "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  TempDir tmp("run");
  const fs::path log = tmp.path / "log.txt";
  const fs::path flight = tmp.path / "flight";
  REQUIRE(run(quote(kQuadsim) + " run " + quote(kSource + "/configs/tilt30_recovery.json") + " --output " +
                  quote(flight.string()),
              log) == 0);
  REQUIRE(fs::is_regular_file(flight / "trajectory.csv"));

  const fs::path full = tmp.path / "run.png";
  const int rc_full = run(script("plot_run.py") + " " + quote(flight.string()) + " --output " + quote(full.string()), log);
  INFO(slurp(log));
  CHECK(rc_full == 0);
  CHECK(is_png(full));

  // Default output DIR/run.png, and the Fig. 3c-style subset with the unwrapped thrust-axis pitch.
  CHECK(run(script("plot_run.py") + " " + quote(flight.string()) + " --panels velocity,pitch --title 'subset'", log) == 0);
  CHECK(is_png(flight / "run.png"));
}

TEST_CASE("plot_montecarlo.py renders a synthetic report to PNG", "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  TempDir tmp("mc");
  const fs::path log = tmp.path / "log.txt";
  const fs::path report = tmp.path / "report.json";
  std::ofstream(report) << synthetic_report().dump(1);

  const int rc = run(script("plot_montecarlo.py") + " " + quote(report.string()) + " --dpi 60", log);
  INFO(slurp(log));
  CHECK(rc == 0);
  CHECK(is_png(tmp.path / "report.png"));  // default: REPORT stem + ".png"
  // No temporary file is left behind by the atomic write.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.path)) entries += e.path().filename().string().rfind(".plot-", 0) == 0;
  CHECK(entries == 0);
}

TEST_CASE("plot tools reject missing or invalid input with exit code 2 and write nothing", "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot error handling not tested");
    return;
  }
  TempDir tmp("bad");
  const fs::path log = tmp.path / "log.txt";
  const fs::path out = tmp.path / "out.png";

  CHECK(run(script("plot_run.py") + " " + quote((tmp.path / "missing").string()) + " --output " + quote(out.string()),
            log) == 2);
  CHECK(run(script("plot_montecarlo.py") + " " + quote((tmp.path / "missing.json").string()) + " --output " +
                quote(out.string()),
            log) == 2);

  json wrong = synthetic_report();
  wrong["schema"] = "quadsim.run/2";
  const fs::path wrong_path = tmp.path / "wrong.json";
  std::ofstream(wrong_path) << wrong.dump();
  CHECK(run(script("plot_montecarlo.py") + " " + quote(wrong_path.string()) + " --output " + quote(out.string()), log) ==
        2);

  json ragged = synthetic_report();
  ragged["runs"]["speed0"].erase(0);
  const fs::path ragged_path = tmp.path / "ragged.json";
  std::ofstream(ragged_path) << ragged.dump();
  CHECK(run(script("plot_montecarlo.py") + " " + quote(ragged_path.string()) + " --output " + quote(out.string()), log) ==
        2);

  INFO(slurp(log));
  CHECK_FALSE(fs::exists(out));
}
