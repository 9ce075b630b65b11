// Issue 15, features: readable tables on stdout and --json for scripts (run, montecarlo, merge),
// `quadsim config list|show|validate`, `montecarlo --resume`, merge's exit code for the verdict, and
// one exit-code rule for output paths (2, refused before any work). Each case runs the binary in a
// fresh sandbox on a small study.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <csignal>
#include <sstream>
#include <string>
#include <vector>

#include "quadsim/verify/statistics.hpp"
#include "sandbox.hpp"

using namespace quadsim_test_cli;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {


std::size_t count_lines_with(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) n += line.find(part) != std::string::npos;
  return n;
}

}  // namespace

SCENARIO("run prints a table of its result, --json prints the summary instead", "[cli]") {
  const Sandbox box;
  const std::string cfg = quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
  WHEN("a flight runs without --json") {
    const Result r = box.quadsim("run " + cfg + " -o out");
    REQUIRE(r.code == 0);
    const json s = box.load("out/summary.json");
    THEN("stdout has the status, one row per claim with its verdict, the final errors and the times") {
      CHECK(contains(r.out, "tilt30_recovery.json: ok, 10 s flown (4000 samples) in "));
      for (const auto& [name, c] : s["claims"].items()) {
        if (!c.is_object()) continue;  // all_hold, theorem2_claims, ...: summaries, not table rows
        INFO(name);
        REQUIRE(count_lines_with(r.out, "  " + name) == 1);
        std::istringstream in(r.out);
        for (std::string line; std::getline(in, line);)
          if (line.rfind("  " + name, 0) == 0 && c.contains("verdict")) {
            const std::string v = c["verdict"] == "not_judged" ? "not judged" : c["verdict"].get<std::string>();
            CHECK(contains(line, "  " + v + "  "));
          }
      }
      CHECK(contains(r.out, "final errors: position "));
      CHECK(contains(r.out, "convergence time (onto the desired path): "));
      CHECK(contains(r.out, "recovery (against the reference, as quadsim compare): recovered at "));
      CHECK(s["recovery"]["recovered"] == true);
      CHECK(contains(r.out, "wrote out/summary.json"));
    }
  }
  WHEN("a controller without a claims monitor flies (PX4, hover start)") {
    const Result r = box.quadsim("run " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/px4.json") + " -o px4");
    REQUIRE(r.code == 0);
    THEN("no claim table of its own and no convergence time, but the generic claims and the recovery") {
      CHECK_FALSE(contains(r.out, "\nclaims ("));
      CHECK_FALSE(contains(r.out, "Lee's claims ("));
      CHECK(contains(r.out, "generic claims ("));
      CHECK(contains(r.out, "recovered (final_recovery_ratio)"));
      CHECK_FALSE(contains(r.out, "convergence time"));
      CHECK(contains(r.out, "recovery (against the reference, as quadsim compare): recovered at 0 s"));
      CHECK(box.load("px4/summary.json")["recovery"]["altitude_lost"] == 0.0);
    }
  }
  WHEN("the Lee controller flies (its own claims monitor, hover start)") {
    const Result r = box.quadsim("run " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/lee.json") + " -o lee");
    REQUIRE(r.code == 0);
    THEN("Lee's claims table names each claim's proposition and whether the start is inside it; no Kang table") {
      CHECK(contains(r.out, "Lee's claims ("));
      CHECK(contains(r.out, "attitude_error_bounded [Prop. 1, outside]"));  // the saturated actuator: outside
      CHECK(contains(r.out, "converged [Prop. 3, outside]"));
      CHECK_FALSE(contains(r.out, "claims (value against threshold; docs/verdicts.md)"));  // Kang's table heading
      const json s = box.load("lee/summary.json");
      CHECK(s["lee_claims"]["claims"]["converged"]["verdict"] == "holds");
      CHECK(s["lee_claims"]["ideal_actuator"] == false);
    }
  }
  WHEN("--json is given") {
    const Result r = box.quadsim("run " + cfg + " -o out --json");
    REQUIRE(r.code == 0);
    THEN("stdout is exactly the summary JSON and the file message goes to stderr") {
      const json printed = json::parse(r.out);
      CHECK(printed == box.load("out/summary.json"));
      CHECK(contains(r.err, "wrote out/summary.json"));
    }
  }
}

SCENARIO("montecarlo and merge print the verdict and the claim table, --json the report", "[cli]") {
  const Sandbox box;
  WHEN("a study runs") {
    const Result r = box.quadsim("montecarlo -c small.json -o r.json");
    REQUIRE(r.code == 0);
    const json rep = box.load("r.json");
    THEN("stdout names the runs, the verdict and one row per claim with the counts of the report") {
      // The claim table ends where the breakdown under it (runs by status, failed claims, margins) starts.
      REQUIRE(contains(r.out, "runs by status:"));
      const std::string table = r.out.substr(0, r.out.find("runs by status:"));
      CHECK(contains(r.out, "r.json: 6 of 6 runs; inside Theorem 2's assumptions: "));
      CHECK(contains(r.out, "verdict: Theorem 2 holds"));
      for (const auto& [name, c] : rep["claims"].items()) {
        INFO(name);
        REQUIRE(count_lines_with(table, "  " + name + " ") == 1);
        std::istringstream in(table);
        for (std::string line; std::getline(in, line);)
          if (line.find("  " + name + " ") == 0) {
            std::istringstream cells(line);
            std::string claim, thm, holds_in, fails_in, nj_in;
            cells >> claim >> thm >> holds_in >> fails_in >> nj_in;
            CHECK(holds_in == c["holds_inside"].dump());
            CHECK(fails_in == c["fails_inside"].dump());
            CHECK(nj_in == c["not_judged_inside"].dump());
          }
      }
    }
  }
  WHEN("--json is given") {
    const Result r = box.quadsim("montecarlo -c small.json -o r.json --json");
    REQUIRE(r.code == 0);
    THEN("stdout is exactly the report") { CHECK(json::parse(r.out) == box.load("r.json")); }
  }
  WHEN("-q is given") {
    const Result r = box.quadsim("montecarlo -q -c small.json -o r.json");
    THEN("nothing is printed") {
      CHECK(r.code == 0);
      CHECK(r.out.empty());
      CHECK(r.err.empty());
    }
  }
  WHEN("shards of a failing study are merged") {
    REQUIRE(box.quadsim("montecarlo -q -c fails.json --shard 1/2 -o f1.json").code == 3);
    REQUIRE(box.quadsim("montecarlo -q -c fails.json --shard 2/2 -o f2.json").code == 3);
    const Result m = box.quadsim("merge f1.json f2.json -o f.json");
    THEN("merge exits 3 like montecarlo, and prints the verdict") {
      CHECK(box.load("f.json")["verdict"]["status"] == "fails");
      CHECK(m.code == 3);
      CHECK(contains(m.out, "verdict: Theorem 2 FAILS"));
    }
  }
}

SCENARIO("quadsim config lists, shows and validates configs", "[cli]") {
  const Sandbox box;
  const std::string configs = std::string(QUADSIM_SOURCE_DIR) + "/configs";
  WHEN("config list runs") {
    const Result r = box.quadsim("config list");
    REQUIRE(r.code == 0);
    THEN("every shipped config is listed once with the start of its description") {
      std::size_t n = 0;
      std::vector<std::pair<std::string, fs::path>> shipped;
      for (const auto& e : fs::directory_iterator(configs))
        if (e.path().extension() == ".json") shipped.emplace_back(e.path().stem().string(), e.path());
      for (const auto& e : fs::directory_iterator(configs + "/compare"))
        if (e.path().extension() == ".json") shipped.emplace_back("compare/" + e.path().stem().string(), e.path());
      for (const auto& [name, path] : shipped) {
        ++n;
        const json doc = json::parse(slurp(path));
        INFO(path);
        CHECK(count_lines_with(r.out, "  " + name + " ") == 1);
        CHECK(contains(r.out, doc["description"].get<std::string>().substr(0, 40)));
      }
      CHECK(n >= 20);
    }
  }
  WHEN("config show gets a NAME and a file with an override") {
    const Result r = box.quadsim("config show tilt30_recovery");
    const Result f = box.quadsim("config show " + quote(configs + "/tilt30_recovery.json") + " --set controller.k_q=2.5");
    REQUIRE(r.code == 0);
    REQUIRE(f.code == 0);
    const json shown = json::parse(r.out), over = json::parse(f.out);
    const json file = json::parse(slurp(configs + "/tilt30_recovery.json"));
    THEN("the vehicle include is read and defaults the file omits are filled in (README's values)") {
      REQUIRE_FALSE(file.contains("checks"));
      CHECK(shown["checks"]["converged_velocity"] == 0.01);     // README "checks" table default
      CHECK(shown["checks"]["min_ud_norm"] == 0.1);
      CHECK(shown["vehicle"].is_object());                       // "vehicles/…json" resolved
      CHECK(shown["vehicle"]["mass"] == json::parse(slurp(configs + "/" + file["vehicle"].get<std::string>()))["mass"]);
      CHECK(over["controller"]["k_q"] == 2.5);
      CHECK(shown["controller"]["k_q"] == file["controller"]["k_q"]);
    }
  }
  WHEN("config validate gets good and bad configs") {
    std::ofstream(box.path("bad.json")) << R"({"vehicle": "x"})";
    json doc = json::parse(slurp(configs + "/tilt30_recovery.json"));
    doc["vehicle"] = json::parse(slurp(configs + "/vehicles/paper_simulation.json"));
    doc["montecarlo"] = {{"velocity_radius", -1}};
    std::ofstream(box.path("bad_mc.json")) << doc.dump();
    const Result good = box.quadsim("config validate montecarlo_default " + quote(configs + "/paper_fig3c_flip.json"));
    const Result bad = box.quadsim("config validate bad_mc.json");
    const Result missing = box.quadsim("config validate no_such_config");
    THEN("valid ones exit 0 with a line each, an invalid one exits 2 naming the file and the field") {
      CHECK(good.code == 0);
      CHECK(count_lines_with(good.out, ": valid (kang controller") == 2);
      CHECK(bad.code == 2);
      CHECK(contains(bad.err, "bad_mc.json: montecarlo.velocity_radius"));
      CHECK(missing.code == 2);
      CHECK(contains(missing.err, "no_such_config: no such file"));
    }
  }
}

SCENARIO("montecarlo --resume flies only what an interrupted study lacks", "[cli]") {
  const Sandbox box;
  // The small study with 10 s flights and more runs (about 2.5 s on one thread), so that an
  // interrupt after 0.3 s lands inside it.
  json doc = box.load("small.json");
  doc["simulation"]["duration"] = 10.0;
  doc["montecarlo"]["n"] = 1000;
  std::ofstream(box.path("s400.json")) << doc.dump(2);
  REQUIRE(box.quadsim("montecarlo -q -c s400.json -o whole.json").code == 0);
  const json whole = comparable(box.load("whole.json"));

  GIVEN("a partial report cut from a complete one (runs 0..119 and 700..999 done)") {
    const json part = cut_report(box.load("whole.json"), [](std::size_t i) { return i < 120 || i >= 700; });
    std::ofstream(box.path("cut.partial.json")) << part.dump(2);
    WHEN("it is resumed") {
      const Result r = box.quadsim("montecarlo --resume cut.partial.json -q");
      THEN("the report goes to the file meant, and equals the uninterrupted one") {
        CHECK(r.code == 0);
        REQUIRE(box.exists("cut"));
        CHECK(comparable(box.load("cut")) == whole);
        CHECK(box.load("cut")["timing"]["resumed_from"]["runs_taken"] == 420);
      }
    }
  }
  GIVEN("a study interrupted by SIGINT") {
    const Result r = box.shell("(" + quote(kBin) + " montecarlo -q -c s400.json -j 1 -o int.json & pid=$!; sleep 0.3; "
                               "kill -INT $pid; wait $pid; echo $? > rc.txt)");
    REQUIRE(slurp(box.path("rc.txt")) == "130\n");
    const json part = box.load("int.json");
    REQUIRE(part["complete"] == false);
    WHEN("it is resumed into another file") {
      const Result res = box.quadsim("montecarlo --resume int.json -o done.json -j 2");
      THEN("the finished report equals the uninterrupted one, whatever the interrupt left") {
        CHECK(res.code == 0);
        CHECK(comparable(box.load("done.json")) == whole);
        CHECK(contains(res.err, "taken from int.json"));
      }
    }
  }
  WHEN("--resume is combined with study options, or given a complete report") {
    for (const char* clash : {"-n 10", "-s 3", "--shard 1/2", "-c small.json", "--set checks.min_ud_norm=0.2"}) {
      json part = box.load("whole.json");
      part["complete"] = false;
      std::ofstream(box.path("p.json")) << part.dump();
      const Result r = box.quadsim(std::string("montecarlo --resume p.json ") + clash);
      INFO(clash);
      CHECK(r.code == 2);
      CHECK(contains(r.err, "--resume: not with "));
    }
    const Result done = box.quadsim("montecarlo --resume whole.json");
    CHECK(done.code == 2);
    CHECK(contains(done.err, "complete report: nothing to resume"));
  }
}

TEST_CASE("an unusable output path exits 2 in every command, before any work", "[cli]") {
  // Before: `run` exited 2 for an unusable output directory, 1 for a folder where summary.json goes;
  // montecarlo exited 1 for an unwritable place.
  const Sandbox box;
  const std::string cfg = quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
  fs::create_directories(box.path("o1/summary.json"));
  const Result run_dir = box.quadsim("run " + cfg + " -o o1");
  CHECK(run_dir.code == 2);
  CHECK(contains(run_dir.err, "--output: "));
  CHECK_FALSE(box.exists("o1/trajectory.csv"));
  std::ofstream(box.path("afile")) << "x";
  const Result run_file = box.quadsim("run " + cfg + " -o afile");
  CHECK(run_file.code == 2);
  CHECK(contains(run_file.err, "--output: "));
  // A missing folder is created (as run -o DIR does); a file in the way of the folder is refused.
  CHECK(box.quadsim("montecarlo -q -c small.json -o new/dir/r.json").code == 0);
  CHECK(box.exists("new/dir/r.json"));
  const Result mc_nodir = box.quadsim("montecarlo -q -c small.json -o afile/r.json");
  CHECK(mc_nodir.code == 2);
  CHECK(contains(mc_nodir.err, "--output: cannot write afile/r.json"));
  const Result cert = box.quadsim("certify " + cfg + " -o .");
  CHECK(cert.code == 2);
  CHECK(contains(cert.err, "--output: "));
}

SCENARIO("quadsim compare flies the same starts under each configuration", "[cli][compare]") {
  const Sandbox box;
  const std::string dir = std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/";
  // 4 s flights on RK4 to keep the test short; the study's own configs otherwise.
  const std::string fast = " --set simulation.duration=4 --set 'simulation.integrator={\"type\":\"rk4\",\"substeps\":1}'";
  const std::string cfgs = quote(dir + "kang_dt.json") + " " + quote(dir + "lee.json") + " " + quote(dir + "px4.json");
  REQUIRE(box.quadsim("compare " + cfgs + " -n 12 -j 1 -q -o c1.json" + fast).code == 0);
  REQUIRE(box.quadsim("compare " + cfgs + " -n 12 -j 2 -o c2.json" + fast).code == 0);
  const json c1 = box.load("c1.json"), c2 = box.load("c2.json");
  THEN("the report does not depend on the thread count") { CHECK(comparable(c1) == comparable(c2)); }
  THEN("every configuration flew the starts of the default study (same tilt0 as montecarlo's run table)") {
    REQUIRE(box.quadsim("montecarlo -q -c small.json -n 12 -o m.json").code == 0);
    const json m = box.load("m.json");
    REQUIRE(c1["configurations"].size() == 3);
    for (const auto& e : c1["configurations"]) {
      INFO(e["name"]);
      CHECK(e["finished"] == 12);
      for (std::size_t i = 0; i < 12; ++i)
        CHECK(e["runs"]["tilt0_deg"][i].get<double>() == Approx(m["runs"]["tilt0_deg"][i].get<double>()).epsilon(1e-12));
      // The tilt bins partition the runs, and recovered counts add up.
      std::size_t runs = 0, rec = 0, rec_table = 0;
      for (const auto& b : e["recovered_by_tilt"]) {
        runs += b["runs"].get<std::size_t>();
        rec += b["recovered"].get<std::size_t>();
      }
      for (const auto& r : e["runs"]["recovered"]) rec_table += r.get<bool>();
      CHECK(runs == 12);
      CHECK(rec == e["recovered"].get<std::size_t>());
      CHECK(rec_table == rec);
    }
    CHECK(c1["configurations"][0]["controller"] == "kang");
    CHECK(c1["configurations"][1]["controller"] == "lee");
    CHECK(c1["configurations"][2]["controller"] == "px4");
  }
  THEN("each tilt bin's recovery fraction has its exact interval, and the table shows the bin's counts") {
    for (const auto& e : c1["configurations"])
      for (const auto& b : e["recovered_by_tilt"]) {
        const std::size_t k = b["recovered"], n = b["runs"];
        if (n == 0) {
          CHECK(b["interval_95"].is_null());
          continue;
        }
        const auto ci = quadsim::verify::clopper_pearson(k, n, 0.95);
        CHECK(b["interval_95"][0].get<double>() == ci.lo);
        CHECK(b["interval_95"][1].get<double>() == ci.hi);
      }
    const Result r = box.quadsim("compare " + cfgs + " -n 12 -j 2 -o c4.json" + fast);
    const json& b0 = c1["configurations"][0]["recovered_by_tilt"][0];
    CHECK(contains(r.out, b0["recovered"].dump() + "/" + b0["runs"].dump()));
  }
  THEN("export writes one CSV row per configuration and start, whose initial attitude has the run's tilt") {
    const Result r = box.quadsim("export c1.json --csv c1.csv");
    REQUIRE(r.code == 0);
    std::istringstream in(slurp(box.path("c1.csv")));
    std::string line;
    std::getline(in, line);
    CHECK(line.rfind("configuration,controller,index,x0,y0,z0,vx0,vy0,vz0,qw0,qx0,qy0,qz0,wx0,wy0,wz0,", 0) == 0);
    std::size_t rows = 0;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
      REQUIRE(f.size() > 16);
      const std::size_t c = rows / 12, i = std::stoul(f[2]);
      CHECK(f[0] == c1["configurations"][c]["name"].get<std::string>());
      // Tilt of q_WB (Hamilton, scalar first): the angle between body z and world z, arccos(1 - 2(qx² + qy²)).
      const double qx = std::stod(f[10]), qy = std::stod(f[11]);
      const double tilt = std::acos(std::clamp(1.0 - 2.0 * (qx * qx + qy * qy), -1.0, 1.0)) * 180.0 / M_PI;
      CHECK(tilt == Approx(c1["configurations"][c]["runs"]["tilt0_deg"][i].get<double>()).margin(1e-6));
      ++rows;
    }
    CHECK(rows == 36);
    CHECK(box.exists("c1.units.json"));
  }
  THEN("the table names each configuration") {
    const Result r = box.quadsim("compare " + cfgs + " -n 3 -o c3.json" + fast);
    CHECK(r.code == 0);
    for (const char* name : {"  kang_dt ", "  lee ", "  px4 "}) CHECK(count_lines_with(r.out, name) == 1);
  }
  THEN("an open-loop config is refused, naming the file") {
    const Result r = box.quadsim("compare " + quote(std::string(QUADSIM_SOURCE_DIR) + "/configs/open_loop_hover.json") + " -n 2");
    CHECK(r.code == 2);
    CHECK(contains(r.err, "open_loop_hover.json: controller.type: compare needs closed-loop controllers"));
  }
}
