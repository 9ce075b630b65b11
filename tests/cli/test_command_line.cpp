// Issue 15: the command line a control engineer can rely on. Numbers are read strictly in decimal,
// range-checked and named in their errors; output paths are checked before the first flight and merge
// does not replace a file it was not told to; contradictory options are refused; montecarlo's exit code
// tells the verdict; the replay commands in a report can be pasted as they are. Each case runs the
// binary in a fresh temporary directory (its working directory) on a small, fast study.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"

#include "sandbox.hpp"

using namespace quadsim_test_cli;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Refusal {
  std::string args;    ///< montecarlo options (shell text)
  std::string option;  ///< the option the error must name
  std::string got;     ///< the text the error must quote
};

/// Each refusal: exit 2 before any flight, "error: --OPTION: ..." quoting what was given, no report.
void check_refusals(const std::vector<Refusal>& cases) {
  const Sandbox box;
  for (const Refusal& c : cases) {
    INFO("quadsim montecarlo -c small.json " << c.args);
    fs::remove(box.path("o.json"));
    const Result r = box.quadsim("montecarlo -q -c small.json " + c.args + " -o o.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "error: " + c.option + ": "));
    CHECK(contains(r.err, "(got \"" + c.got + "\")"));
    CHECK_FALSE(box.exists("o.json"));
  }
}

}  // namespace

TEST_CASE("montecarlo refuses negative and non-decimal numbers, naming the option", "[cli]") {
  // Before: `-n -5` and `--n=-5` flew the config's n runs with exit 0, `-s -1` used the config's seed,
  // and `--shard 1/-3` flew nothing and reported complete.
  check_refusals({{"-n -5", "--n", "-5"},
                  {"--n=-5", "--n", "-5"},
                  {"-n 0x3", "--n", "0x3"},
                  {"-n +5", "--n", "+5"},
                  {"-n 2.5", "--n", "2.5"},
                  {"-n ''", "--n", ""},
                  {"-s -1", "--seed", "-1"},
                  {"--seed=-1", "--seed", "-1"},
                  {"-s 1e3", "--seed", "1e3"},
                  {"-j -1", "--threads", "-1"},
                  {"-j 2x", "--threads", "2x"},
                  {"--shard 1/-3", "--shard", "1/-3"},
                  {"--shard -1/3", "--shard", "-1/3"},
                  {"--shard +1/2", "--shard", "+1/2"},
                  {"--shard 1", "--shard", "1"},
                  {"--shard 1/2/3", "--shard", "1/2/3"},
                  {"--shard ''", "--shard", ""}});
}

TEST_CASE("montecarlo refuses numbers out of range, naming the option and not the config", "[cli]") {
  // Before: a seed just above 2^62 went through a double, was rounded to 2^62 and accepted; a larger
  // one was blamed on "<embedded default>: montecarlo.seed".
  check_refusals({{"-n 0", "--n", "0"},
                  {"-n 100000001", "--n", "100000001"},
                  {"-s 4611686018427387905", "--seed", "4611686018427387905"},
                  {"-s 18446744073709551616", "--seed", "18446744073709551616"},
                  {"-j 0", "--threads", "0"},
                  {"-j 1025", "--threads", "1025"},
                  {"--shard 0/2", "--shard", "0/2"},
                  {"--shard 3/2", "--shard", "3/2"},
                  {"--shard 1/100000001", "--shard", "1/100000001"}});
  const Sandbox box;
  const Result r = box.quadsim("montecarlo -q -s 9223372036854775807 -o o.json");
  CHECK(r.code == 2);
  CHECK(contains(r.err, "error: --seed: "));
  CHECK_FALSE(contains(r.err, "montecarlo.seed"));
  CHECK_FALSE(contains(r.err, "<embedded default>"));
}

TEST_CASE("montecarlo reads leading zeros as decimal", "[cli]") {
  // Before: strtol with base 0 read 010 as octal 8.
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -n 010 -o n.json").code == 0);
  const json n = box.load("n.json");
  CHECK(n["n"] == 10);
  CHECK(n["finished"] == 10);
  REQUIRE(box.quadsim("montecarlo -q -c small.json -s 010 -o s.json").code == 0);
  const json s = box.load("s.json");
  CHECK(s["seed"] == 10);
  CHECK(s["config"]["montecarlo"]["seed"] == 10);
  REQUIRE(box.quadsim("montecarlo -q -c small.json -n 12 -j 010 -o j.json").code == 0);
  CHECK(box.load("j.json")["timing"]["threads"] == 10);
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 02/03 -o k.json").code == 0);
  const json k = box.load("k.json");
  CHECK(k["shard"]["index"] == 2);
  CHECK(k["shard"]["count"] == 3);
}

TEST_CASE("montecarlo keeps a seed above 2^53 exactly", "[cli]") {
  // Before: the seed went through a double: 2^53 + 1 was recorded (and sampled) as 2^53.
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -s 9007199254740993 -o odd.json").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json -s 9007199254740992 -o even.json").code == 0);
  const json odd = box.load("odd.json"), even = box.load("even.json");
  CHECK(odd["seed"].is_number_unsigned());
  CHECK(odd["seed"].get<std::uint64_t>() == 9007199254740993ULL);
  CHECK(odd["config"]["montecarlo"]["seed"].get<std::uint64_t>() == 9007199254740993ULL);
  CHECK(contains(slurp(box.path("odd.json")), "9007199254740993"));
  // The sampler used it: the two seeds give different starts.
  CHECK(odd["runs"]["tilt0_deg"] != even["runs"]["tilt0_deg"]);
  // The top of the range is accepted.
  REQUIRE(box.quadsim("montecarlo -q -c small.json -n 1 -s 4611686018427387904 -o top.json").code == 0);
  CHECK(box.load("top.json")["seed"].get<std::uint64_t>() == (std::uint64_t{1} << 62));
}

TEST_CASE("run --index is decimal and checked against the report", "[cli]") {
  // Before: --index 010 replayed run 8.
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -n 12 -o r.json").code == 0);
  const json rep = box.load("r.json");
  REQUIRE(box.quadsim("run --replay r.json --index 010 -o replay").code == 0);
  const json s = box.load("replay/summary.json");
  CHECK(s["replay"]["index"] == 10);
  CHECK(s["min_qtilde0"] == rep["runs"]["min_qtilde0"][10]);
  for (const std::string bad : {"-1", "0x1", "1.0", "", "12", "18446744073709551616"}) {
    INFO("--index '" << bad << "'");
    const Result r = box.quadsim("run --replay r.json --index '" + bad + "' -o bad");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "error: --index: "));
    CHECK(contains(r.err, "(got \"" + bad + "\")"));
    CHECK_FALSE(box.exists("bad/summary.json"));
  }
}

TEST_CASE("montecarlo checks --output before the first flight", "[cli]") {
  // Before: both flew the whole study, then failed to write the report (exit 1).
  const Sandbox box;
  fs::create_directories(box.path("existing_dir"));
  for (const std::string out : {"existing_dir", "''"}) {
    INFO("-o " << out);
    const Result r = box.quadsim("montecarlo -c small.json -o " + out);
    CHECK(r.code == 2);
    CHECK(contains(r.err, "error: --output: "));
    CHECK_FALSE(contains(r.err, "runs in"));  // no summary line: nothing was flown
  }
  CHECK(fs::is_empty(box.path("existing_dir")));
}

TEST_CASE("merge without -o does not replace an existing montecarlo.json", "[cli]") {
  // Before: `merge A B` silently replaced ./montecarlo.json.
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 1/2 -o s1.json").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 2/2 -o s2.json").code == 0);
  std::ofstream(box.path("montecarlo.json")) << "precious";
  const Result refused = box.quadsim("merge s1.json s2.json");
  CHECK(refused.code == 2);
  CHECK(contains(refused.err, "error: --output: "));
  CHECK(contains(refused.err, "montecarlo.json"));
  CHECK(slurp(box.path("montecarlo.json")) == "precious");
  // Told to, it replaces it; with no file there, the default name is used.
  REQUIRE(box.quadsim("merge s1.json s2.json -o montecarlo.json").code == 0);
  CHECK(box.load("montecarlo.json")["complete"] == true);
  fs::remove(box.path("montecarlo.json"));
  REQUIRE(box.quadsim("merge s1.json s2.json").code == 0);
  CHECK(box.load("montecarlo.json")["finished"] == 6);
  // A directory or an empty name is refused like in montecarlo.
  CHECK(box.quadsim("merge s1.json s2.json -o .").code == 2);
  CHECK(box.quadsim("merge s1.json s2.json -o ''").code == 2);
}

TEST_CASE("contradictory or incomplete options are refused", "[cli]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
  {  // Before: CONFIG was silently ignored.
    const Result r = box.quadsim("run --replay r.json --index 1 small.json -o out1");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--replay and a CONFIG are mutually exclusive"));
    CHECK_FALSE(box.exists("out1"));
  }
  {  // Before: -q silently won.
    const Result r = box.quadsim("montecarlo -c small.json -q --progress -o p.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--quiet"));
    CHECK(contains(r.err, "--progress"));
    CHECK_FALSE(box.exists("p.json"));
  }
  {  // Before: a range error about --index "-1", an option never given.
    const Result r = box.quadsim("run --replay r.json -o out2");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--replay needs --index"));
    CHECK_FALSE(box.exists("out2"));
  }
  {  // Before: "give a config file or ...", which does not say that --index was ignored.
    const Result r = box.quadsim("run --index 1 -o out3");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--index needs --replay"));
    CHECK_FALSE(box.exists("out3"));
  }
  {  // Neither a CONFIG nor --replay.
    const Result r = box.quadsim("run -o out4");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "CONFIG"));
    CHECK(contains(r.err, "--replay REPORT --index I"));
    CHECK_FALSE(box.exists("out4"));
  }
}

TEST_CASE("montecarlo exits 3 when the verdict is \"fails\", after writing the complete report", "[cli]") {
  // Before: exit 0 whatever the verdict.
  const Sandbox box;
  const Result fails = box.quadsim("montecarlo -c fails.json -o f.json");
  CHECK(fails.code == 3);
  REQUIRE(box.exists("f.json"));
  const json f = box.load("f.json");
  CHECK(f["complete"] == true);
  CHECK(f["verdict"]["status"] == "fails");
  CHECK(f["finished"] == 6);
  const Result holds = box.quadsim("montecarlo -q -c small.json -o h.json");
  CHECK(holds.code == 0);
  CHECK(box.load("h.json")["verdict"]["status"] == "holds");
  // Documented in both help texts.
  const Result help = box.quadsim("montecarlo --help");
  CHECK(help.code == 0);
  CHECK(contains(help.out, "3 complete and \"fails\""));
  CHECK(contains(help.out, "130"));
  const Result top = box.quadsim("--help");
  CHECK(contains(top.out, "montecarlo's verdict is \"fails\""));
}

TEST_CASE("worst_runs[].replay is a command that can be pasted as it is", "[cli]") {
  // Before: "quadsim run --replay REPORT --index I --output DIR", with placeholders.
  const Sandbox box;
  const std::string report = "my study.json";  // a space: the command must quote it
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o '" + report + "'").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 1/2 -o s1.json").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 2/2 -o s2.json").code == 0);
  REQUIRE(box.quadsim("merge s1.json s2.json -o merged.json").code == 0);
  for (const auto& [file, quoted] : {std::pair<std::string, std::string>{report, "'my study.json'"},
                                     std::pair<std::string, std::string>{"merged.json", "merged.json"}}) {
    const json rep = box.load(file);
    std::size_t commands = 0;
    for (const auto& [claim, list] : rep["worst_runs"].items()) {
      for (const json& w : list) {
        INFO(file << ": worst_runs." << claim << ": " << w["replay"]);
        const std::string cmd = w["replay"].get<std::string>();
        const std::string i = std::to_string(w["index"].get<std::uint64_t>());
        CHECK_FALSE(contains(cmd, "REPORT"));
        CHECK_FALSE(contains(cmd, " DIR"));
        CHECK(cmd == "quadsim run --replay " + quoted + " --index " + i + " --output out/run_" + i);
        ++commands;
      }
    }
    REQUIRE(commands > 0);
  }
  // Pasted into a shell (with this build's binary for `quadsim`), the first one replays its run.
  const json rep = box.load(report);
  const json& w = rep["worst_runs"]["converged"][0];
  const std::string cmd = w["replay"].get<std::string>();
  const std::string i = std::to_string(w["index"].get<std::uint64_t>());
  REQUIRE(box.shell(quote(kBin) + cmd.substr(std::string("quadsim").size())).code == 0);
  const json s = box.load("out/run_" + i + "/summary.json");
  CHECK(s["replay"]["index"] == w["index"]);
  CHECK(s["min_qtilde0"] == rep["runs"]["min_qtilde0"][w["index"].get<std::size_t>()]);
}

SCENARIO("Settings of a study are used as documented or refused", "[cli]") {
  const Sandbox box;
  const std::string src = QUADSIM_SOURCE_DIR;
  GIVEN("a shipped flight config whose vehicle is a file (configs/tilt30_recovery.json)") {
    WHEN("it is used for a study") {
      const Result r = box.quadsim("montecarlo -q -c " + quote(src + "/configs/tilt30_recovery.json") + " -n 4 -o t.json");
      THEN("it works (the vehicle include is resolved as for run), and the study samples its own starts") {
        CHECK(r.code == 0);
        REQUIRE(box.exists("t.json"));
        const json rep = box.load("t.json");
        CHECK(rep["finished"] == 4);
        // initial_state is not used by a study: it is not recorded, and a note says so
        CHECK_FALSE(rep["config"].contains("initial_state"));
        CHECK(contains(rep["notes"][0].get<std::string>(), "samples its own initial states"));
        // no montecarlo section: the default study's ranges (README), not a zero box
        CHECK(rep["config"]["montecarlo"]["body_rate_radius"] == 0.5);
        CHECK(rep["config"]["montecarlo"]["position_max"] == json({1.0, 1.0, 1.0}));
      }
    }
  }
  GIVEN("a config with an invalid montecarlo section") {
    json doc = box.load("small.json");
    doc["montecarlo"]["velocity_radius"] = -1;
    std::ofstream(box.path("badmc.json")) << doc.dump();
    for (const char* cmd : {"run badmc.json -o out", "certify badmc.json -o c.json", "montecarlo -q -c badmc.json -o m.json"}) {
      WHEN(std::string("quadsim ") + cmd) {
        const Result r = box.quadsim(cmd);
        THEN("it is refused with exit 2, the field named, nothing written") {
          CHECK(r.code == 2);
          CHECK(contains(r.err, "montecarlo.velocity_radius"));
          CHECK_FALSE(box.exists("out/summary.json"));
          CHECK_FALSE(box.exists("c.json"));
          CHECK_FALSE(box.exists("m.json"));
        }
      }
    }
  }
  GIVEN("a uniform attitude distribution with a max_tilt_deg") {
    json doc = box.load("small.json");
    doc["montecarlo"]["attitude"] = {{"distribution", "uniform"}, {"max_tilt_deg", 30}};
    std::ofstream(box.path("tilt.json")) << doc.dump();
    const Result r = box.quadsim("montecarlo -q -c tilt.json -o m.json");
    THEN("it is refused, not silently flown at every tilt") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "montecarlo.attitude.max_tilt_deg"));
    }
  }
}

SCENARIO("merge names what is missing or different", "[cli]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 1/3 -o s1.json").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json --shard 3/3 -o s3.json").code == 0);
  WHEN("a shard is missing") {
    const Result r = box.quadsim("merge s1.json s3.json -o m.json");
    THEN("the report is written, marked incomplete with the shard named, and the exit code is 1") {
      CHECK(r.code == 1);
      CHECK(contains(r.err, "shard(s) [2] of 3 missing"));
      REQUIRE(box.exists("m.json"));
      const json m = box.load("m.json");
      CHECK(m["complete"] == false);
      CHECK(m["missing_shards"]["indices"] == json({2}));
    }
  }
  WHEN("a shard is there but partial (its study was interrupted)") {
    // Shard 2/3 of the small study with 10 s flights and 3000 runs (about 2.5 s on one thread), so that an
    // interrupt after 0.3 s lands inside it; its report is complete: false.
    json doc = box.load("small.json");
    doc["simulation"]["duration"] = 10.0;
    doc["montecarlo"]["n"] = 3000;
    std::ofstream(box.path("long.json")) << doc.dump(2);
    REQUIRE(box.quadsim("montecarlo -q -c long.json --shard 1/3 -o l1.json").code == 0);
    REQUIRE(box.quadsim("montecarlo -q -c long.json --shard 3/3 -o l3.json").code == 0);
    box.shell("(" + quote(kBin) + " montecarlo -q -c long.json --shard 2/3 -j 1 -o l2.json & pid=$!; sleep 0.3; "
              "kill -INT $pid; wait $pid)");
    REQUIRE(box.load("l2.json")["complete"] == false);
    const Result r = box.quadsim("merge l1.json l2.json l3.json -o m.json");
    THEN("the report is written, marked incomplete, the partial shard named, and the exit code is 1") {
      CHECK(r.code == 1);
      CHECK(contains(r.err, "shard(s) [2] partial"));
      CHECK(box.load("m.json")["complete"] == false);
      CHECK_FALSE(box.load("m.json").contains("missing_shards"));
    }
  }
  WHEN("a shard comes from another seed") {
    REQUIRE(box.quadsim("montecarlo -q -c small.json -s 9 --shard 2/3 -o x2.json").code == 0);
    const Result r = box.quadsim("merge s1.json x2.json s3.json -o m.json");
    THEN("the error says the seeds differ (not 'different configurations')") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "different seeds (9 vs 1)"));
      CHECK_FALSE(box.exists("m.json"));
    }
  }
}

SCENARIO("Messages name the file and say what was found", "[cli]") {
  const Sandbox box;
  const std::string src = QUADSIM_SOURCE_DIR;
  WHEN("certify is given an open-loop config") {
    const Result r = box.quadsim("certify " + quote(src + "/configs/open_loop_hover.json"));
    THEN("the error names the file and the field") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "open_loop_hover.json"));
      CHECK(contains(r.err, "controller.type"));
    }
  }
  WHEN("vehicle.mass is null") {
    json doc = box.load("small.json");
    doc["vehicle"]["mass"] = nullptr;
    std::ofstream(box.path("null.json")) << doc.dump();
    const Result r = box.quadsim("run null.json -o out");
    THEN("the message says null once") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "vehicle.mass"));
      CHECK(contains(r.err, "(got null)"));
      CHECK_FALSE(contains(r.err, "null null"));
    }
  }
  WHEN("checks.lyapunov_Q has the wrong size") {
    json doc = box.load("small.json");
    doc["checks"]["lyapunov_Q"] = {1, 1, 1};
    std::ofstream(box.path("q.json")) << doc.dump();
    const Result r = box.quadsim("run q.json -o out");
    THEN("the error names the file and the key, and nothing is written") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "q.json"));
      CHECK(contains(r.err, "checks.lyapunov_Q"));
      CHECK_FALSE(box.exists("out"));
    }
  }
}

SCENARIO("--progress into a file writes whole lines and no ETA before a run has finished", "[cli]") {
  const Sandbox box;
  const Result r = box.quadsim("montecarlo -c small.json -n 6 --progress -o p.json");
  REQUIRE(r.code == 0);
  CHECK(r.err.find('\r') == std::string::npos);
  CHECK(contains(r.err, "[montecarlo] 6/6 runs"));
  CHECK_FALSE(contains(r.err, "0/6 runs  0.0 runs/s  ETA 0 s"));
  // every progress report is its own line
  std::istringstream lines(r.err);
  int progress_lines = 0;
  for (std::string line; std::getline(lines, line);) progress_lines += contains(line, "[montecarlo]");
  CHECK(progress_lines >= 1);
}

SCENARIO("run checks its output files before flying, and a unit-suffix typo is pointed at", "[cli]") {
  const Sandbox box;
  const std::string src = QUADSIM_SOURCE_DIR;
  WHEN("DIR/summary.json is a folder") {
    fs::create_directories(box.path("out/summary.json"));
    const Result r = box.quadsim("run " + quote(src + "/configs/tilt30_recovery.json") + " -o out");
    THEN("nothing is flown or written, and the error names it") {
      CHECK(r.code != 0);
      CHECK(contains(r.err, "summary.json is a directory"));
      CHECK_FALSE(box.exists("out/trajectory.csv"));
    }
  }
  WHEN("axis_angle is given angle_rad instead of angle_deg") {
    json doc = box.load("small.json");
    doc["initial_state"] = {{"attitude", {{"axis_angle", {{"axis", {1, 0, 0}}, {"angle_rad", 0.5}}}}}};
    std::ofstream(box.path("rad.json")) << doc.dump();
    const Result r = box.quadsim("run rad.json -o out");
    THEN("the error suggests angle_deg") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "angle_rad"));
      CHECK(contains(r.err, "did you mean \"angle_deg\""));
    }
  }
}

SCENARIO("--set overrides a config value, validated like the file and recorded", "[cli]") {
  const Sandbox box;
  const std::string src = QUADSIM_SOURCE_DIR, cfg = quote(src + "/configs/tilt30_recovery.json");
  WHEN("run gets two overrides, one into an array") {
    const Result r = box.quadsim("run " + cfg + " --set controller.k_q=2.5 --set 'controller.K_v[2]=3' -o out");
    THEN("the flight uses them and the summary records them") {
      CHECK(r.code == 0);
      const json s = box.load("out/summary.json");
      CHECK(s["config"]["controller"]["k_q"] == 2.5);
      CHECK(s["config"]["controller"]["K_v"] == json({2.5, 2.5, 3.0}));
      CHECK(s["overrides"] == json({"controller.k_q=2.5", "controller.K_v[2]=3"}));
    }
  }
  WHEN("the key is misspelt") {
    const Result r = box.quadsim("run " + cfg + " --set controller.kq=2.5 -o out");
    THEN("it is refused like a misspelt key in the file") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "controller.kq: unknown key; did you mean \"k_q\"?"));
      CHECK_FALSE(box.exists("out/summary.json"));
    }
  }
  WHEN("the value is invalid or the syntax wrong") {
    CHECK(box.quadsim("run " + cfg + " --set vehicle.mass=-1 -o out").code == 2);
    const Result r = box.quadsim("run " + cfg + " --set controller.k_q -o out");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "--set: must be key.path=value"));
  }
  WHEN("montecarlo and certify get an override") {
    const Result m = box.quadsim("montecarlo -q -c small.json --set checks.min_ud_norm=0.2 -o m.json");
    CHECK(m.code == 0);
    CHECK(box.load("m.json")["config"]["checks"]["min_ud_norm"] == 0.2);
    CHECK(box.load("m.json")["overrides"] == json({"checks.min_ud_norm=0.2"}));
    // a gain that breaks Theorem 2's gain condition: certify says so with exit 3
    CHECK(box.quadsim("certify " + cfg + " --set controller.lambda_u=0.01 -o c.json").code == 3);
  }
  WHEN("a replay is given an override") {
    REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
    const Result r = box.quadsim("run --replay r.json --index 1 --set controller.k_q=2 -o out");
    REQUIRE(box.quadsim("run --replay r.json --index 1 -o plain").code == 0);
    THEN("it flies the report's run from its start with the override, recorded as such") {
      CHECK(r.code == 0);
      const json s = box.load("out/summary.json"), plain = box.load("plain/summary.json");
      CHECK(s["overrides"] == json({"controller.k_q=2"}));
      CHECK(s["config"]["controller"]["k_q"] == 2.0);
      CHECK(plain["config"]["controller"]["k_q"] != 2.0);
      CHECK(s["config"]["initial_state"] == plain["config"]["initial_state"]);
      CHECK(s["replay"]["index"] == 1);
    }
  }
}

SCENARIO("Every summary and report says what produced it, and --version prints the same", "[cli]") {
  const Sandbox box;
  const std::string src = QUADSIM_SOURCE_DIR;
  const Result v = box.quadsim("--version");
  CHECK(v.code == 0);
  for (const char* part : {"quadsim ", "git commit: ", "SUNDIALS 6.", "compiler: "}) CHECK(contains(v.out, part));
  REQUIRE(box.quadsim("run " + quote(src + "/configs/tilt30_recovery.json") + " -o out").code == 0);
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o m.json").code == 0);
  for (const json& doc : {box.load("out/summary.json"), box.load("m.json")}) {
    const json& p = doc["provenance"];
    for (const char* key : {"quadsim_version", "git_commit", "git_dirty", "sundials_version", "sundials_build", "compiler",
                            "cxx_flags", "command_line", "utc_time", "host"})
      CHECK(p.contains(key));
    CHECK(p["git_commit"].get<std::string>().size() >= 7);
    CHECK(contains(p["command_line"].get<std::string>(), "quadsim"));
  }
  CHECK(contains(box.load("m.json")["provenance"]["command_line"].get<std::string>(), "montecarlo -q -c small.json"));
}

SCENARIO("export writes the per-run table as CSV with each run's initial state", "[cli]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o m.json").code == 0);
  REQUIRE(box.quadsim("export m.json --csv runs.csv").code == 0);
  const json rep = box.load("m.json");
  std::istringstream in(slurp(box.path("runs.csv")));
  std::string header;
  std::getline(in, header);
  std::vector<std::string> names;
  for (std::size_t p = 0, q; p <= header.size(); p = q + 1) {
    q = header.find(',', p);
    if (q == std::string::npos) q = header.size();
    names.push_back(header.substr(p, q - p));
  }
  auto col = [&](const std::string& n) {
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == n) return i;
    FAIL("no column " << n);
    return std::size_t(0);
  };
  int rows = 0;
  for (std::string line; std::getline(in, line); ++rows) {
    std::vector<std::string> f;
    for (std::size_t p = 0, q; p <= line.size(); p = q + 1) {  // the small study's fields have no commas
      q = line.find(',', p);
      if (q == std::string::npos) q = line.size();
      f.push_back(line.substr(p, q - p));
    }
    REQUIRE(f.size() == names.size());
    auto num = [&](const std::string& n) { return std::stod(f[col(n)]); };
    // The initial state against quantities the report computed from it, by independent formulas:
    // tilt = angle(R e_z, e_z) with cos = 1 − 2(qx² + qy²); speed and body rate are norms.
    const double qx = num("qx0"), qy = num("qy0");
    CHECK(std::acos(1 - 2 * (qx * qx + qy * qy)) * 180 / M_PI == Approx(num("tilt0_deg")).margin(1e-9));
    CHECK(std::hypot(num("vx0"), num("vy0"), num("vz0")) == Approx(num("speed0")).margin(1e-12));
    CHECK(std::hypot(num("wx0"), num("wy0"), num("wz0")) == Approx(num("body_rate0")).margin(1e-12));
    CHECK(f[col("status")] == rep["runs"]["status"][rows].get<std::string>());
  }
  CHECK(rows == 6);
  // A file that is not a report is refused, and nothing is written.
  CHECK(box.quadsim("export small.json --csv bad.csv").code == 2);
  CHECK_FALSE(box.exists("bad.csv"));
}

SCENARIO("trajectory.csv has a sidecar naming each column's unit", "[cli]") {
  const Sandbox box;
  REQUIRE(box.quadsim("run " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json") + " -o out").code == 0);
  const json u = box.load("out/trajectory.units.json")["units"];
  std::istringstream in(slurp(box.path("out/trajectory.csv")));
  std::string header;
  std::getline(in, header);
  std::size_t n = 0;
  for (std::size_t p = 0, q; p <= header.size(); p = q + 1, ++n) {
    q = header.find(',', p);
    if (q == std::string::npos) q = header.size();
    CHECK(u.contains(header.substr(p, q - p)));
  }
  CHECK(u.size() == n);
  CHECK(u["t"] == "s");
  CHECK(u["wx"] == "rad/s");
  CHECK(u["tau_z"] == "N m");
  CHECK(u["tilt_deg"] == "deg");
}
