// What a new user met at the command line: the study summary under the claim table (failures by status
// and claim, worst runs with replay commands, margins inside the assumptions), an interrupted compare,
// did-you-mean, shipped config names from any folder, and the small rough corners of options and
// messages. Each case runs the binary in a fresh temporary directory (tests/cli/sandbox.hpp).
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <string>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kSrc = QUADSIM_SOURCE_DIR;

std::string g4(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

/// The minimum of a per-run column over the runs inside the assumptions, and its run index (from the
/// report itself: an independent reading of what the table prints).
std::pair<double, std::uint64_t> inside_min(const json& rep, const char* column) {
  const json& runs = rep["runs"];
  double m = std::numeric_limits<double>::infinity();
  std::uint64_t at = 0;
  for (std::size_t i = 0; i < runs["index"].size(); ++i)
    if (runs["inside_assumptions"][i] == true && runs[column][i].is_number() && runs[column][i].get<double>() < m) {
      m = runs[column][i].get<double>();
      at = runs["index"][i].get<std::uint64_t>();
    }
  return {m, at};
}

/// `s` with every run of spaces made one space (table columns are padded to their widest cell).
std::string squash(const std::string& s) {
  std::string out;
  for (char c : s)
    if (c != ' ' || out.empty() || out.back() != ' ') out += c;
  return out;
}

/// The line of `text` that starts (after spaces) with `head`, its runs of spaces squashed to one; "" if
/// none. Compare it with expectations written with single spaces.
std::string line_starting(const std::string& text, const std::string& head) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    line = squash(line);
    const std::size_t b = line.find_first_not_of(' ');
    if (b != std::string::npos && line.compare(b, head.size(), head) == 0) return line;
  }
  return "";
}

}  // namespace

SCENARIO("a failing study's table shows failures by status and claim, worst runs to replay, and margins", "[cli]") {
  const Sandbox box;
  GIVEN("a study whose converged claim fails for every run (threshold 1e-12 m)") {
    const Result r = box.quadsim("montecarlo -c fails.json -o r.json -j 1");
    REQUIRE(r.code == 3);
    const json rep = box.load("r.json");
    THEN("the runs by status are counted as the report counts them") {
      CHECK(contains(r.out, "runs by status: ok " + rep["failures"]["ok"].dump() + ", diverged " +
                                rep["failures"]["diverged"].dump()));
    }
    THEN("the failing claim has its worst run, its error against its threshold, and a replay command") {
      const json& w = rep["worst_runs"]["converged"][0];
      REQUIRE(w["holds"] == false);
      const std::string row = line_starting(r.out, "converged yes " + rep["claims"]["converged"]["fails_inside"].dump());
      CHECK_FALSE(row.empty());
      CHECK(contains(row, " " + w["index"].dump() + " yes " + w["status"].get<std::string>() + " "));
      // value = the error itself, with its ratio to the threshold (checks.converged_position 1e-12)
      REQUIRE(w["quantity"] == "position_error");
      CHECK(w["ratio"].get<double>() == Approx(w["value"].get<double>() / 1e-12));
      CHECK(contains(row, "position_error " + g4(w["value"].get<double>()) + " (" + g4(w["ratio"].get<double>()) +
                              " x threshold) 1e-12"));
      const std::string replay = "quadsim run --replay r.json --index " + w["index"].dump() + " --output out/run_" + w["index"].dump();
      CHECK(contains(r.out, "converged (run " + w["index"].dump() + "): " + replay));
      AND_THEN("the printed replay command flies that run") {
        const Result rr = box.quadsim(replay.substr(std::string("quadsim ").size()));
        CHECK((rr.code == 0 || rr.code == 3));
        CHECK(box.load("out/run_" + w["index"].dump() + "/summary.json")["replay"]["index"] == w["index"]);
      }
    }
    THEN("the margins inside are min over the inside runs, against the threshold, with the difference") {
      const auto [m, at] = inside_min(rep, "min_ud_norm");
      REQUIRE(std::isfinite(m));
      const std::string row = line_starting(r.out, "min |u_d| [m/s^2]");
      CHECK(contains(row, " " + g4(m) + " " + std::to_string(at) + " "));
      CHECK(contains(row, " 0.1 " + g4(m - 0.1)));  // threshold, then min - threshold
      const auto [q, qat] = inside_min(rep, "min_qtilde0");
      CHECK(contains(line_starting(r.out, "min q~0"), " " + g4(q) + " " + std::to_string(qat) + " "));
      const auto [d, dat] = inside_min(rep, "decay_rate");
      CHECK(contains(line_starting(r.out, "decay rate [1/s]"), " " + g4(d) + " " + std::to_string(dat) + " "));
    }
    THEN("the claim that is not Theorem 2's says so in its row") {
      CHECK(contains(line_starting(r.out, "lyapunov_nonincreasing"), "lyapunov_nonincreasing no "));
      CHECK(contains(r.out, "lyapunov_nonincreasing is not a Theorem 2 claim: reported, not part of the verdict"));
    }
  }
  GIVEN("a study whose threshold lies above every run's min |u_d|") {
    const Result r = box.quadsim("montecarlo -c small.json --set checks.min_ud_norm=3 -n 20 -o u.json -j 1");
    const json rep = box.load("u.json");
    const auto [m, at] = inside_min(rep, "min_ud_norm");
    THEN("a negative margin is printed as such") {
      if (std::isfinite(m) && m < 3.0) CHECK(contains(line_starting(r.out, "min |u_d| [m/s^2]"), " 3 " + g4(m - 3.0)));
      CHECK(contains(r.out, "margins of the " + rep["inside_assumptions"]["count"].dump() + " run(s) inside"));
    }
  }
  GIVEN("a study where every claim holds (negative control)") {
    const Result r = box.quadsim("montecarlo -c small.json -o ok.json -j 1");
    REQUIRE(r.code == 0);
    THEN("no failed-claims section, but the status line and the margins") {
      CHECK_FALSE(contains(r.out, "failed claims"));
      CHECK_FALSE(contains(r.out, "replay the worst runs"));
      CHECK(contains(r.out, "runs by status: ok 6, diverged 0"));
      const auto [m, at] = inside_min(box.load("ok.json"), "min_ud_norm");
      CHECK(contains(line_starting(r.out, "min |u_d| [m/s^2]"), " " + g4(m) + " " + std::to_string(at) + " "));
    }
  }
}

SCENARIO("an interrupted compare says how many starts each configuration finished, and that it cannot resume", "[cli]") {
  const Sandbox box;
  json doc = box.load("small.json");
  doc["simulation"]["duration"] = 10.0;
  doc["montecarlo"]["n"] = 2000;
  std::ofstream(box.path("a.json")) << doc.dump(2);
  std::ofstream(box.path("b.json")) << doc.dump(2);
  const Result r = box.shell("(" + quote(kBin) + " compare a.json b.json -j 1 -o c.json & pid=$!; sleep 0.5; "
                             "kill -INT $pid; wait $pid; echo $? > rc.txt)");
  REQUIRE(slurp(box.path("rc.txt")) == "130\n");
  const json rep = box.load("c.json");
  REQUIRE(rep["complete"] == false);
  const std::string a = rep["configurations"][0]["finished"].dump(), b = rep["configurations"][1]["finished"].dump();
  CHECK(rep["configurations"][0]["finished"].get<int>() < 2000);
  const std::string counts = "a " + a + " of 2000, b " + b + " of 2000 starts finished";
  CHECK(contains(r.out, "(INCOMPLETE: " + counts + ")"));
  CHECK(contains(r.err, "INTERRUPTED: " + counts));
  CHECK(contains(r.err, "compare has no --resume"));
  const Result res = box.quadsim("compare --resume c.json");
  CHECK(res.code == 2);
  CHECK(contains(res.err, "--resume: compare cannot continue an interrupted comparison"));
}

TEST_CASE("a misspelt subcommand or option gets a did-you-mean", "[cli]") {
  const Sandbox box;
  const Result sub = box.quadsim("montecarl -n 2");
  CHECK(sub.code == 2);
  CHECK(contains(sub.err, "did you mean quadsim montecarlo (for montecarl)?"));
  const Result opt = box.quadsim("montecarlo -c small.json --thread 2");
  CHECK(opt.code == 2);
  CHECK(contains(opt.err, "did you mean --threads (for --thread)?"));
  const Result nested = box.quadsim("config lst");
  CHECK(contains(nested.err, "did you mean list (for lst)?"));
  // Negative control: nothing near.
  const Result far = box.quadsim("zzzzzzzzzz");
  CHECK(far.code == 2);
  CHECK_FALSE(contains(far.err, "did you mean"));
}

TEST_CASE("shipped config names work in run, certify, montecarlo and compare from any folder", "[cli]") {
  const Sandbox box;  // its folder has no configs/
  const Result c = box.quadsim("certify tilt30_recovery -o cert.json");
  CHECK(c.code == 0);
  CHECK(box.exists("cert.json"));
  const Result run = box.quadsim("run tilt30_recovery.json --set simulation.duration=0.5 -o out");
  CHECK(run.code == 0);
  CHECK(box.exists("out/summary.json"));
  const Result readme_path = box.quadsim("certify configs/tilt30_recovery.json -o cert2.json");
  CHECK(readme_path.code == 0);
  const Result mc = box.quadsim("montecarlo -q -c montecarlo_default -n 2 --set simulation.duration=0.5 -o m.json");
  CHECK((mc.code == 0 || mc.code == 3));  // half-second flights may not converge: the verdict is not the point
  CHECK(box.load("m.json")["config"]["vehicle"]["mass"] == 1.5);
  const Result cmp = box.quadsim("compare -q compare/kang_dt compare/px4 -n 2 --set simulation.duration=0.5 -o c.json");
  CHECK(cmp.code == 0);
  CHECK(box.load("c.json")["configurations"][1]["name"] == "px4");
  // A file of that name in the folder wins over the shipped one; a name that is neither is an error naming it.
  const Result none = box.quadsim("run no_such_config -o out2");
  CHECK(none.code == 2);
  CHECK(contains(none.err, "no_such_config"));
}

TEST_CASE("a copied config whose vehicle include breaks suggests config show", "[cli]") {
  const Sandbox box;
  fs::copy_file(kSrc + "/configs/tilt30_recovery.json", box.path("mine.json"));
  const Result r = box.quadsim("run mine.json -o out");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "vehicle: included file"));
  CHECK(contains(r.err, "quadsim config show NAME > mine.json"));
  // The suggestion works: the shown config carries its vehicle.
  const Result shown = box.quadsim("config show tilt30_recovery");
  REQUIRE(shown.code == 0);
  std::ofstream(box.path("shown.json")) << shown.out;
  CHECK(box.quadsim("certify shown.json -o c.json").code == 0);
  // ... and keeps the description, whole.
  CHECK(json::parse(shown.out)["description"] == json::parse(slurp(kSrc + "/configs/tilt30_recovery.json"))["description"]);
}

TEST_CASE("montecarlo and compare fly a controller rate the 100 Hz output rate does not divide", "[cli]") {
  const Sandbox box;
  const Result m = box.quadsim("montecarlo -c small.json -n 2 --set controller.rate_hz=40 -o m.json -j 1");
  CHECK((m.code == 0 || m.code == 3));
  CHECK(contains(m.err, "simulation.output_rate_hz 100 Hz does not divide controller.rate_hz 40 Hz"));
  const json rep = box.load("m.json");
  CHECK(rep["config"]["simulation"]["output_rate_hz"] == 40.0);
  CHECK(rep["config"]["controller"]["rate_hz"] == 40.0);
  // The report replays (its resolved config is consistent).
  CHECK(box.quadsim("run --replay m.json --index 0 -o out").code != 2);
  const Result c = box.quadsim("compare -q small.json -n 2 --set controller.rate_hz=40 -o c.json");
  CHECK(c.code == 0);
  // Negative control: run writes a trajectory, so there the rule still holds and names the field.
  const Result r = box.quadsim("run " + quote(kSrc + "/configs/tilt30_recovery.json") + " --set controller.rate_hz=40 -o out2");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "simulation.output_rate_hz: must divide controller.rate_hz"));
}

TEST_CASE("set overrides refuse empty keys and overflowing numbers, and a NaN in a file is named as such", "[cli]") {
  const Sandbox box;
  const std::string cfg = quote(kSrc + "/configs/tilt30_recovery.json");
  for (const char* bad : {"vehicle..mass=3", ".vehicle.mass=3", "vehicle.mass.=3", "controller.[0]=1"}) {
    INFO(bad);
    const Result r = box.quadsim("certify " + cfg + " --set " + quote(bad));
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--set: "));
    CHECK(contains(r.err, "has an empty key"));
  }
  const Result big = box.quadsim("certify " + cfg + " --set vehicle.mass=1e999");
  CHECK(big.code == 2);
  CHECK(contains(big.err, "--set: vehicle.mass: 1e999 overflows a double"));
  CHECK_FALSE(contains(big.err, "string"));
  // Control: an ordinary value still applies, and a non-JSON text is still a string (named as such).
  CHECK(box.quadsim("certify " + cfg + " --set vehicle.mass=1.6 -o c.json").code == 0);
  CHECK(box.load("c.json").is_object());

  json doc = json::parse(slurp(kSrc + "/configs/montecarlo_default.json"));
  std::string text = doc.dump(2);
  const std::string from = "\"mass\": 1.5";
  REQUIRE(text.find(from) != std::string::npos);
  for (const char* word : {"NaN", "-Infinity"}) {
    INFO(word);
    std::string t = text;
    t.replace(t.find(from), from.size(), std::string("\"mass\": ") + word);
    std::ofstream(box.path("nan.json")) << t;
    const Result r = box.quadsim("config validate nan.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, std::string("vehicle.mass: ") + word + " is not JSON; use null or a number (line "));
    // The position once.
    CHECK(r.err.find("line ") == r.err.rfind("line "));
  }
  // A syntax error gives its position once too.
  std::ofstream(box.path("comma.json")) << "{\"vehicle\": {\"mass\": 1.5,}}";
  const Result comma = box.quadsim("config validate comma.json");
  CHECK(comma.code == 2);
  CHECK(contains(comma.err, "malformed JSON at line 1, column"));
  CHECK(comma.err.find("line ") == comma.err.rfind("line "));
}

TEST_CASE("falsify takes -c and short claim names, and prints margins for people", "[cli]") {
  const Sandbox box;
  const Result r = box.quadsim("falsify -c small.json --claim ud --budget 3 -j 1 -o f.json");
  CHECK(r.code == 0);
  const json rep = box.load("f.json");
  CHECK(rep["claim"] == "ud_bounded_away_from_zero");
  const std::string best = line_starting(r.out, "best flight:");
  REQUIRE_FALSE(best.empty());
  CHECK_FALSE(contains(best, "\""));
  const double margin = rep["best"]["margin"].get<double>();
  CHECK(contains(best, "margin " + g4(margin) + ","));
  CHECK(contains(best, "value " + g4(rep["best"]["value"].get<double>()) + " against threshold "));
  // Both forms of the config at once is refused, naming the option.
  const Result both = box.quadsim("falsify small.json -c small.json --claim ud --budget 1 -o g.json");
  CHECK(both.code == 2);
  CHECK(contains(both.err, "-c/--config"));
  // --help lists the short names.
  CHECK(contains(box.quadsim("falsify --help").out, "ud = ud_bounded_away_from_zero"));
}

TEST_CASE("the help says which numbers are reals and which commands exit 130", "[cli]") {
  const Sandbox box;
  const std::string top = box.quadsim("--help").out;
  CHECK(contains(top, "(--until-bound 1e-3, --confidence 0.95) are real numbers"));
  CHECK(contains(top, "130 montecarlo, compare or falsify was interrupted"));
  CHECK(contains(box.quadsim("compare --help").out, "130 interrupted by SIGINT/SIGTERM"));
  CHECK(contains(box.quadsim("falsify --help").out, "130 interrupted"));
}

TEST_CASE("config validate checks every file and reports each bad one", "[cli]") {
  const Sandbox box;
  json doc = box.load("small.json");
  doc["vehicle"]["mass"] = -1;
  std::ofstream(box.path("bad1.json")) << doc.dump();
  doc["vehicle"]["mass"] = 1.5;
  doc["controller"]["k_q"] = -2;
  std::ofstream(box.path("bad2.json")) << doc.dump();
  const Result r = box.quadsim("config validate bad1.json small.json bad2.json");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "bad1.json: vehicle.mass"));
  CHECK(contains(r.err, "bad2.json: controller.k_q"));
  CHECK(contains(r.out, "small.json: valid"));
  CHECK(contains(r.err, "2 of 3 configs are not valid"));
  CHECK(box.quadsim("config validate small.json").code == 0);  // control
}

TEST_CASE("config list --long prints whole descriptions", "[cli]") {
  const Sandbox box;
  // The longest description of a shipped config, which the one-line list cuts.
  std::string longest, name;
  for (const auto& e : fs::directory_iterator(kSrc + "/configs"))
    if (e.path().extension() == ".json") {
      const json d = json::parse(slurp(e.path()));
      if (d.contains("description") && d["description"].get<std::string>().size() > longest.size()) {
        longest = d["description"];
        name = e.path().stem().string();
      }
    }
  REQUIRE(longest.size() > 110);
  const Result shortl = box.quadsim("config list");
  CHECK(contains(shortl.out, "(config list --long)"));
  const Result r = box.quadsim("config list --long");
  CHECK(r.code == 0);
  // Every word, in order, after the config's name.
  std::string flat;
  std::istringstream in(r.out.substr(r.out.find("\n" + name + " (")));
  for (std::string w; in >> w;) flat += w + " ";
  std::string want;
  std::istringstream in2(longest);
  for (std::string w; in2 >> w;) want += w + " ";
  CHECK(contains(flat, want));
}

SCENARIO("resume refuses an edited partial report and a target holding another study", "[cli]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o whole.json").code == 0);
  const json whole = box.load("whole.json");
  const json part = cut_report(whole, [](std::size_t i) { return i < 3; });
  WHEN("the partial report's config was edited") {
    json edited = part;
    edited["config"]["controller"]["k_q"] = 7.0;
    std::ofstream(box.path("e.json")) << edited.dump();
    const Result r = box.quadsim("montecarlo -q --resume e.json -o e_done.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--resume: e.json: its config does not match its config_hash"));
    CHECK_FALSE(box.exists("e_done.json"));
  }
  WHEN("the file it would finish into holds another study") {
    REQUIRE(box.quadsim("montecarlo -q -c small.json -s 99 -o other.json").code == 0);
    fs::copy_file(box.path("other.json"), box.path("x.json"));
    std::ofstream(box.path("x.json.partial.json")) << part.dump();
    const std::string before = slurp(box.path("x.json"));
    const Result r = box.quadsim("montecarlo -q --resume x.json.partial.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "x.json exists and is not a report of the study"));
    CHECK(slurp(box.path("x.json")) == before);
    CHECK(box.exists("x.json.partial.json"));
  }
  WHEN("the file it finishes into is an earlier report of the same study (control)") {
    fs::copy_file(box.path("whole.json"), box.path("y.json"));
    std::ofstream(box.path("y.json.partial.json")) << part.dump();
    const Result r = box.quadsim("montecarlo --resume y.json.partial.json");
    CHECK(r.code == 0);
    CHECK(comparable(box.load("y.json")) == comparable(whole));
    THEN("the consumed partial report is removed, and it says so") {
      CHECK_FALSE(box.exists("y.json.partial.json"));
      CHECK(contains(r.err, "removed y.json.partial.json"));
    }
  }
}

TEST_CASE("merge names a bad input before complaining about its output", "[cli]") {
  const Sandbox box;
  std::ofstream(box.path("montecarlo.json")) << "{}";
  fs::create_directory(box.path("shards"));
  const Result r = box.quadsim("merge shards");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "shards"));
  CHECK(contains(r.err, "is a directory"));
  CHECK_FALSE(contains(r.err, "exists and merge replaces"));
}

TEST_CASE("run's table has a Thm 2 column and a verdict line, and a study config says what it flies", "[cli]") {
  const Sandbox box;
  const Result r = box.quadsim("run " + quote(kSrc + "/configs/tilt30_recovery.json") + " -o out");
  REQUIRE(r.code == 0);
  CHECK(contains(line_starting(r.out, "claim "), "Thm 2"));
  CHECK(contains(line_starting(r.out, "ud_bounded_away_from_zero"), " yes "));
  CHECK(contains(line_starting(r.out, "lyapunov_nonincreasing"), "lyapunov_nonincreasing no "));
  CHECK(contains(r.out, "lyapunov_nonincreasing is not a Theorem 2 claim: reported, not part of the verdict"));
  const json s = box.load("out/summary.json");
  const std::string v = s["claims"]["theorem2_verdict"];
  CHECK(contains(r.out, std::string("Theorem 2 on this flight: ") + (v == "holds" ? "its claims hold" : v == "fails" ? "a claim FAILS" : "not judged") +
                            "; the start is " + s["claims"]["theorem2_assumptions"]["status"].get<std::string>()));
  CHECK_FALSE(contains(r.err, "a study config"));  // it has an initial_state

  const Result study = box.quadsim("run small.json -o out2");
  CHECK(contains(study.err, "small.json: note: a study config (it has a montecarlo section) with no initial_state"));
}

TEST_CASE("run names the failed assumption in its table", "[cli]") {
  const Sandbox box;
  const Result r = box.quadsim("run " + quote(kSrc + "/configs/tilt30_recovery.json") +
                               " --set controller.actuator=saturated -o out");
  const json s = box.load("out/summary.json");
  REQUIRE(s["claims"]["theorem2_assumptions"]["failed"].size() > 0);
  const std::string failed = s["claims"]["theorem2_assumptions"]["failed"][0];
  CHECK(contains(line_starting(r.out, "theorem2_assumptions"), "failed: " + failed));
  CHECK(contains(r.out, "(failed: " + failed));
}

TEST_CASE("certify blames the gains, not checks.lyapunov_Q, when huge gains break the certificate", "[cli]") {
  const Sandbox box;
  const std::string cfg = quote(kSrc + "/configs/tilt30_recovery.json");
  const Result r = box.quadsim("certify " + cfg + " --set 'controller.K_v=[1e300,1e300,1e300]'");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "tilt30_recovery.json: controller: the certificate cannot be computed for these gains"));
  CHECK(contains(r.err, "the largest gain is controller.K_v[0] = 1e+300"));
  CHECK_FALSE(contains(r.err, "json: checks.lyapunov_Q:"));
  // Control: a Q of the wrong size is still Q's fault, named as before.
  const Result q = box.quadsim("certify " + cfg + " --set 'checks.lyapunov_Q=[1,2]'");
  CHECK(q.code == 2);
  CHECK(contains(q.err, "checks.lyapunov_Q: must be 6x6"));
}

SCENARIO("certify's summary names the vehicle-dependent numbers: hover speed, thrust/weight, the certified bounds",
         "[cli][certify]") {
  const Sandbox box;
  const Result r = box.quadsim("certify small.json -o c.json");
  REQUIRE(r.code == 0);
  const json c = box.load("c.json");
  char q0[32], ud[32], hover[32];
  std::snprintf(q0, sizeof q0, "%.4g rad/s to keep q~0 >= 0", c["omega_tilde_bound_qtilde0"].get<double>());
  std::snprintf(ud, sizeof ud, "%.4g rad/s to keep |u_d| > 0", c["omega_tilde_bound_ud_at_g"].get<double>());
  std::snprintf(hover, sizeof hover, "hover %.0f rad/s", c["hover_rotor_speed"].get<double>());
  for (const char* part : {q0, ud, hover}) {
    INFO(part);
    CHECK(r.err.find(part) != std::string::npos);
  }
  AND_THEN("a heavier vehicle's summary differs, and failing gains certify nothing") {
    const Result heavy = box.quadsim("certify small.json --set vehicle.mass=2.5 --set 'vehicle.inertia=[0.03,0.03,0.055]' "
                                     "--set vehicle.max_rotor_speed=2000 -o h.json");
    CHECK(heavy.err.substr(heavy.err.find("vehicle:")) != r.err.substr(r.err.find("vehicle:")));
    const Result weak = box.quadsim("certify small.json --set controller.lambda_u=0.01 -o w.json");
    CHECK(weak.code == 3);
    CHECK(weak.err.find("certified |w~(0)| (DT start): none (the gain condition fails)") != std::string::npos);
  }
}

SCENARIO("export writes a units sidecar beside the CSV naming every column's unit, none for stdout", "[cli][export]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -c small.json -q -o mc.json").code == 0);
  REQUIRE(box.quadsim("export mc.json --csv runs.csv").code == 0);
  const json u = box.load("runs.units.json");
  CHECK(u["file"] == "runs.csv");
  std::ifstream in(box.path("runs.csv"));
  std::string header;
  std::getline(in, header);
  std::stringstream ss(header);
  for (std::string col; std::getline(ss, col, ',');) {
    INFO(col);
    REQUIRE(u["units"].contains(col));
    CHECK(u["units"][col] != "");
  }
  CHECK(u["units"]["x0"] == "m");
  CHECK(u["units"]["wz0"] == "rad/s");
  CHECK(u["units"]["min_ud_norm"] == "m/s^2");
  CHECK(u["units"]["tilt0_deg"] == "deg");
  fs::remove(box.path("runs.units.json"));
  REQUIRE(box.quadsim("export mc.json --csv -").code == 0);
  CHECK_FALSE(fs::exists(box.path("runs.units.json")));
  CHECK_FALSE(fs::exists(box.path("-.units.json")));
}
