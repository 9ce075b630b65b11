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

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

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

/// A small report in the "quadsim.montecarlo/2" schema (the per-run `runs` table of src/montecarlo/batch.cpp
/// build_report) covering every outcome class, inside / outside / unknown assumptions, claims that hold, fail or
/// are not judged (null), null decay rates / convergence times and runs without a certified ω̃(0) bound.
json synthetic_report() {
  const char* claim_names[] = {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero", "exponential_decay",
                               "lyapunov_nonincreasing", "converged"};
  json runs;
  for (const char* c : {"index", "tilt0_deg", "body_rate0", "speed0", "status", "message", "inside_assumptions",
                        "assumptions", "all_claims_hold", "theorem2_claims_hold", "failed_claims", "not_judged",
                        "converged_quantity", "min_ud_norm", "min_qtilde0", "decay_rate", "convergence_time",
                        "omega_tilde0", "omega_tilde0_bound"})
    runs[c] = json::array();
  for (const char* c : claim_names) runs[std::string("claim_") + c] = json::array();
  const int n = 24;
  for (int i = 0; i < n; ++i) {
    const double tilt = 7.5 * i;
    const char* status = (i == 5) ? "diverged" : (i == 17) ? "solver_failure" : (i == 20) ? "controller_failure" : "ok";
    const bool ok = std::string(status) == "ok";
    const std::string assumptions = (i == 11) ? "unknown" : tilt < 90.0 ? "inside" : "outside";
    const bool has_bound = i % 6 != 3;  // a few runs have no certified bound (null)
    json claim[5];
    for (auto& c : claim) c = ok ? json(true) : json(nullptr);
    if (i == 19 || i == 22) claim[0] = claim[2] = false;  // two runs fail claims
    if (i == 8) claim[2] = nullptr;                        // decay not judged (window too short)
    if (i % 4 == 1 && ok) claim[3] = false;                // V's monotonicity: outside the verdict
    bool all = true, t2 = true;
    std::string failed, not_judged;
    for (int c = 0; c < 5; ++c) {
      const bool holds = claim[c].is_boolean() && claim[c].get<bool>();
      all = all && holds;
      if (c != 3) t2 = t2 && holds;
      if (claim[c].is_boolean() && !claim[c].get<bool>()) failed += (failed.empty() ? "" : ",") + std::string(claim_names[c]);
      if (claim[c].is_null() && ok) not_judged += std::string(claim_names[c]) + ": fit window too short";
      runs[std::string("claim_") + claim_names[c]].push_back(claim[c]);
    }
    runs["index"].push_back(i);
    runs["tilt0_deg"].push_back(tilt);
    runs["body_rate0"].push_back(0.4 * (i % 7));
    runs["speed0"].push_back(0.25 * (i % 5));
    runs["status"].push_back(status);
    runs["message"].push_back(ok ? "" : "synthetic failure");
    runs["inside_assumptions"].push_back(assumptions == "inside");
    runs["assumptions"].push_back(assumptions);
    runs["all_claims_hold"].push_back(all);
    runs["theorem2_claims_hold"].push_back(t2);
    runs["failed_claims"].push_back(failed);
    runs["not_judged"].push_back(not_judged);
    runs["converged_quantity"].push_back("velocity_error");
    runs["min_ud_norm"].push_back(9.8 - 0.05 * tilt);
    runs["min_qtilde0"].push_back(i == 0 ? 1.0 : 1.0 - std::pow(10.0, -9.0 + 0.35 * i));
    runs["decay_rate"].push_back(ok && i != 8 ? json(1.5 - 0.004 * tilt) : json(nullptr));
    runs["convergence_time"].push_back(ok ? json(2.0 + 0.01 * tilt) : json(nullptr));
    runs["omega_tilde0"].push_back(0.35 * (i % 7));
    runs["omega_tilde0_bound"].push_back(has_bound ? json(7.5 - 0.03 * tilt) : json(nullptr));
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
          {"verdict",
           {{"status", "fails"},
            {"theorem2_claims",
             {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero", "exponential_decay", "converged"}}}},
          {"runs", runs}};
}

/// The lines of plot_run.py's summary panel for DIR/summary.json (summary_lines, printed one per line).
std::string summary_panel_text(const fs::path& dir, const fs::path& log) {
  const fs::path out = dir.parent_path() / (dir.filename().string() + "_summary.txt");
  const std::string code = "import sys, json; sys.path.insert(0, sys.argv[1]); sys.dont_write_bytecode = True; "
                           "import plot_run; lines = plot_run.summary_lines(json.load(open(sys.argv[2]))); "
                           "open(sys.argv[3], 'w').write(chr(10).join(lines) + chr(10))";
  const int rc = run(quote(kPython) + " -c " + quote(code) + " " + quote(kSource + "/tools") + " " +
                         quote((dir / "summary.json").string()) + " " + quote(out.string()),
                     log);
  return rc == 0 ? slurp(out) : std::string();
}

/// The values of column `name` of a trajectory.csv, as text.
std::vector<std::string> csv_column(const fs::path& csv, const std::string& name) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ss(l);
    for (std::string f; std::getline(ss, f, ',');) v.push_back(f);
    return v;
  };
  const std::vector<std::string> header = split(line);
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) return {};
  const std::size_t k = static_cast<std::size_t>(it - header.begin());
  std::vector<std::string> values;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = split(line);
    values.push_back(k < f.size() ? f[k] : std::string());
  }
  return values;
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

  // The summary panel states every verdict: no "?" placeholder (all_hold used to print as "all_hold: ?").
  const std::string text = summary_panel_text(flight, log);
  INFO("summary panel:\n" << text);
  CHECK_FALSE(text.empty());
  CHECK(text.find('?') == std::string::npos);
  CHECK(text.find("Theorem 2 assumptions: inside") != std::string::npos);
  CHECK(text.find("Theorem 2 claims (verdict: ") != std::string::npos);
  CHECK(text.find("all checks hold: ") != std::string::npos);
}

TEST_CASE("plot_run.py names the failing assumption of the Fig. 3a step flight", "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  TempDir tmp("fig3a");
  const fs::path log = tmp.path / "log.txt";
  const fs::path flight = tmp.path / "fig3a";
  REQUIRE(run(quote(kQuadsim) + " run " + quote(kSource + "/configs/paper_fig3a_velocity_step.json") + " --output " +
                  quote(flight.string()),
              log) == 0);
  const std::string text = summary_panel_text(flight, log);
  INFO(slurp(log) << "summary panel:\n" << text);
  CHECK(text.find('?') == std::string::npos);
  // The velocity steps are not smooth: that assumption is named, not the (met) omega bound "0 vs 7.42".
  CHECK(text.find("Theorem 2 assumptions: outside") != std::string::npos);
  CHECK(text.find("not met: smooth_reference") != std::string::npos);
  CHECK(text.find("FAILS (0 vs") == std::string::npos);
  const fs::path png = tmp.path / "fig3a.png";
  CHECK(run(script("plot_run.py") + " " + quote(flight.string()) + " --panels velocity,attitude --output " +
                quote(png.string()),
            log) == 0);
  CHECK(is_png(png));
}

TEST_CASE("an open-loop flight has NaN reference columns and is plotted without a reference", "[plots]") {
  TempDir tmp("open_loop");
  const fs::path log = tmp.path / "log.txt";
  const fs::path flight = tmp.path / "open_loop";
  REQUIRE(run(quote(kQuadsim) + " run " + quote(kSource + "/configs/open_loop_hover.json") + " --output " +
                  quote(flight.string()),
              log) == 0);
  const fs::path csv = flight / "trajectory.csv";
  REQUIRE(fs::is_regular_file(csv));
  // The open-loop controller has no reference and no law: those columns are "nan", not a fake 0 or 1.
  for (const char* column : {"xd", "yd", "zd", "vxd", "vyd", "vzd", "ud_norm", "qtilde0", "qtilde1", "psid",
                             "wtr_x", "qtilde_flip"}) {
    const std::vector<std::string> values = csv_column(csv, column);
    INFO("column " << column);
    REQUIRE_FALSE(values.empty());
    CHECK(std::all_of(values.begin(), values.end(), [](const std::string& v) { return v == "nan"; }));
  }
  // The flown state is real numbers.
  const std::vector<std::string> z = csv_column(csv, "z");
  REQUIRE_FALSE(z.empty());
  CHECK(std::none_of(z.begin(), z.end(), [](const std::string& v) { return v.find("nan") != std::string::npos; }));

  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  const fs::path png = tmp.path / "open_loop.png";
  const int rc = run(script("plot_run.py") + " " + quote(flight.string()) + " --output " + quote(png.string()), log);
  const std::string out = slurp(log);
  INFO(out);
  CHECK(rc == 0);
  CHECK(is_png(png));
  CHECK(out.find("panel 'control' skipped") != std::string::npos);  // ||u_d|| and q~0 are all NaN
  const std::string text = summary_panel_text(flight, log);
  INFO("summary panel:\n" << text);
  CHECK(text.find('?') == std::string::npos);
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

  // A report from before the omega_tilde0 / assumptions / claim_* columns still renders (|ω| map, no bound curve).
  json old = synthetic_report();
  for (const char* c : {"omega_tilde0", "omega_tilde0_bound", "assumptions", "claim_ud_bounded_away_from_zero"})
    old["runs"].erase(c);
  const fs::path old_path = tmp.path / "old.json";
  std::ofstream(old_path) << old.dump();
  CHECK(run(script("plot_montecarlo.py") + " " + quote(old_path.string()) + " --dpi 60", log) == 0);
  CHECK(is_png(tmp.path / "old.png"));
  INFO(slurp(log));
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

TEST_CASE("plot_counterexamples.py renders the corpus over a study's map, and refuses bad input with exit 2",
          "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  TempDir tmp("cx");
  const fs::path log = tmp.path / "log.txt";
  const fs::path report = tmp.path / "mc.json";
  REQUIRE(run(quote(kQuadsim) + " montecarlo -n 30 -q -o " + quote(report.string()), log) == 0);
  const fs::path out = tmp.path / "img" / "cx.png";  // a missing folder is created
  const std::string corpus = quote(kSource + "/tests/counterexamples");
  int rc = run(script("plot_counterexamples.py") + " " + quote(report.string()) + " --corpus " + corpus +
                   " --dpi 50 --output " + quote(out.string()),
               log);
  INFO(slurp(log));
  CHECK(rc == 0);
  CHECK(is_png(out));
  int cases = 0;
  for (const auto& e : fs::directory_iterator(kSource + "/tests/counterexamples")) cases += e.path().extension() == ".json";
  REQUIRE(cases > 0);
  CHECK(slurp(log).find(std::to_string(cases) + " corpus cases over 30 runs") != std::string::npos);

  const fs::path bad_out = tmp.path / "bad.png";
  CHECK(run(script("plot_counterexamples.py") + " " + quote((tmp.path / "missing.json").string()) + " --output " +
                quote(bad_out.string()),
            log) == 2);
  const fs::path bad_corpus = tmp.path / "corpus";
  fs::create_directories(bad_corpus);
  std::ofstream(bad_corpus / "x.json") << R"({"schema": "quadsim.run/2"})";
  CHECK(run(script("plot_counterexamples.py") + " " + quote(report.string()) + " --corpus " +
                quote(bad_corpus.string()) + " --output " + quote(bad_out.string()),
            log) == 2);
  CHECK_FALSE(fs::exists(bad_out));
}

TEST_CASE("plot_compare.py draws each configuration's recovery fraction by tilt bin, and refuses bad input with exit 2",
          "[plots]") {
  if (!matplotlib_available()) {
    WARN("/usr/bin/python3 cannot import matplotlib and numpy: plot rendering not tested (tools/setup.sh installs them)");
    return;
  }
  TempDir tmp("cmp");
  const fs::path log = tmp.path / "log.txt";
  const fs::path report = tmp.path / "cmp.json";
  REQUIRE(run(quote(kQuadsim) + " compare " + quote(kSource + "/configs/compare/kang_dt.json") + " " +
                  quote(kSource + "/configs/compare/px4.json") + " -n 12 -q -o " + quote(report.string()),
              log) == 0);
  const fs::path out = tmp.path / "img" / "cmp.png";  // a missing folder is created
  int rc = run(script("plot_compare.py") + " " + quote(report.string()) + " --dpi 50 --output " + quote(out.string()), log);
  INFO(slurp(log));
  CHECK(rc == 0);
  CHECK(is_png(out));
  // The curves against the report's per-run table (tilt0_deg, recovered) binned by tilt_bins_deg here,
  // not the report's own recovered_by_tilt: one line per configuration, at the bin centres, in percent.
  const std::string code =
      "import sys, json; sys.path.insert(0, sys.argv[1]); sys.dont_write_bytecode = True\n"
      "import plot_compare\n"
      "rep = json.load(open(sys.argv[2])); fig = plot_compare.render(rep); lines = fig.axes[0].get_lines()\n"
      "assert len(lines) == len(rep['configurations']) == 2, len(lines)\n"
      "edges = rep['tilt_bins_deg']\n"
      "for line, e in zip(lines, rep['configurations']):\n"
      "    xs, ys = [], []\n"
      "    for lo, hi in zip(edges[:-1], edges[1:]):\n"
      "        inbin = [r for t, r in zip(e['runs']['tilt0_deg'], e['runs']['recovered']) if lo <= t < hi or (hi == edges[-1] and t == hi)]\n"
      "        if inbin: xs.append((lo + hi) / 2); ys.append(100.0 * sum(1 for r in inbin if r) / len(inbin))\n"
      "    assert list(line.get_xdata()) == xs, (list(line.get_xdata()), xs)\n"
      "    assert [round(y, 9) for y in line.get_ydata()] == [round(y, 9) for y in ys], (list(line.get_ydata()), ys)\n"
      "    assert min(ys) < 100.0 or e['name'] == 'kang_dt', 'px4 recovers every run: the check sees no partial bin'\n"
      "print('curves ok')\n";
  const fs::path check_log = tmp.path / "check.txt";
  CHECK(run(quote(kPython) + " -c " + quote(code) + " " + quote(kSource + "/tools") + " " + quote(report.string()),
            check_log) == 0);
  INFO(slurp(check_log));
  CHECK(slurp(check_log).find("curves ok") != std::string::npos);

  const fs::path bad_out = tmp.path / "bad.png";
  CHECK(run(script("plot_compare.py") + " " + quote((tmp.path / "missing.json").string()) + " --output " +
                quote(bad_out.string()),
            log) == 2);
  json rep = json::parse(slurp(report));
  rep["configurations"][0].erase("recovered_by_tilt");
  std::ofstream(tmp.path / "malformed.json") << rep.dump();
  CHECK(run(script("plot_compare.py") + " " + quote((tmp.path / "malformed.json").string()) + " --output " +
                quote(bad_out.string()),
            log) == 2);
  CHECK(slurp(log).find("malformed quadsim.compare/1 report (KeyError: 'recovered_by_tilt')") != std::string::npos);
  rep["schema"] = "quadsim.montecarlo/3";
  std::ofstream(tmp.path / "wrong.json") << rep.dump();
  CHECK(run(script("plot_compare.py") + " " + quote((tmp.path / "wrong.json").string()) + " --output " +
                quote(bad_out.string()),
            log) == 2);
  CHECK_FALSE(fs::exists(bad_out));
}
