// `montecarlo --until-bound P [--confidence C] [--max-n N]` (sequential study with an alpha-spending
// sequence of Clopper-Pearson bounds), the verdict's bound in words, and `stability_gate
// --max-failure-prob P`. Each case runs the binary in a fresh sandbox on the small 1 s RK4 study (its
// montecarlo.n is 6: the cases give the cap with --max-n or -n).
#include <catch2/catch.hpp>

#include "quadsim/verify/statistics.hpp"
#include "sandbox.hpp"

using namespace quadsim_test_cli;
using nlohmann::json;

namespace {


std::string gate() { return "/usr/bin/python3 " + quote(std::string(QUADSIM_SOURCE_DIR) + "/tools/stability_gate") + " "; }

}  // namespace

SCENARIO("montecarlo --until-bound stops at the first look whose sequential bound is below P", "[cli][stats]") {
  const Sandbox box;
  // With no failure the bound at look j (after 100·2^(j-1) runs, of which most are inside) is about
  // ln(1/alpha_j)/n_inside: ~3.5e-2, 2.5e-2, 1.5e-2 for looks 1-3 at 95 %. P = 0.02 stops at look 3.
  const Result r = box.quadsim("montecarlo -c small.json --until-bound 0.02 --max-n 100000 -j 2 -o b.json");
  REQUIRE(r.code == 0);
  const json rep = box.load("b.json");
  const json& u = rep["until_bound"];
  const json& looks = u["looks"];
  REQUIRE(u["stopped"] == "bound");
  REQUIRE(looks.size() >= 2);
  const std::size_t last = looks.size() - 1;
  THEN("the looks follow the doubling schedule and each bound is the alpha-spending Clopper-Pearson bound") {
    for (std::size_t j = 0; j < looks.size(); ++j) {
      INFO("look " << j + 1);
      CHECK(looks[j]["look"] == j + 1);
      CHECK(looks[j]["runs"] == (std::uint64_t{100} << j));
      CHECK(looks[j]["failed_inside"] == 0);
      CHECK(looks[j]["upper"].get<double>() ==
            quadsim::verify::sequential_upper(0, looks[j]["inside"], j + 1, 0.95));
      CHECK(looks[j]["alpha_spent"].get<double>() == quadsim::verify::spent_alpha(j + 1, 0.95));
    }
  }
  THEN("the stopping look is the first below P: its bound is below, the previous look's is not") {
    CHECK(looks[last]["upper"].get<double>() < 0.02);
    CHECK(looks[last - 1]["upper"].get<double>() >= 0.02);
    CHECK(u["stopped_at_look"] == last + 1);
    CHECK(last + 1 == 3);  // the schedule's arithmetic above, for this study (about 90 % of runs inside)
    CHECK(u["bound_reached"] == true);
    CHECK(u["upper"] == looks[last]["upper"]);
    CHECK(rep["n"] == looks[last]["runs"]);
    CHECK(rep["finished"] == looks[last]["runs"]);
    CHECK(rep["complete"] == true);
  }
  THEN("the rule is recorded, and the verdict states the sequential bound in words") {
    CHECK(contains(u["rule"].get<std::string>(), "alpha_j = alpha * 6 / (pi^2 j^2)"));
    const json& fp = rep["verdict"]["failure_probability_inside"];
    CHECK(fp["upper"] == u["upper"]);
    CHECK(fp["upper"].get<double>() > fp["upper_95"].get<double>());  // the price of stopping on the results
    const std::string text = fp["text"];
    CHECK(text == "failure probability inside the assumptions < " + quadsim::verify::format_bound(fp["upper"]) +
                      " (95 %, 0 of " + looks[last]["inside"].dump() + "; sequential bound, look 3, --until-bound)");
    CHECK(contains(r.out, "  " + text + "\n"));
    CHECK(contains(r.err, "until-bound: stopped at look 3 (400 runs): bound below the target"));
  }
  THEN("the runs are those of the fixed-n study of the same size, and -j 1 gives the same report") {
    REQUIRE(box.quadsim("montecarlo -q -c small.json -n 400 -o fixed.json").code == 0);
    json a = comparable(rep), f = comparable(box.load("fixed.json"));
    a.erase("until_bound");
    for (const char* k : {"upper", "confidence", "rule", "text"}) {
      a["verdict"]["failure_probability_inside"].erase(k);
      f["verdict"]["failure_probability_inside"].erase(k);
    }
    CHECK(a == f);
    REQUIRE(box.quadsim("montecarlo -q -c small.json --until-bound 0.02 --max-n 100000 -j 1 -o b1.json").code == 0);
    CHECK(comparable(box.load("b1.json")).dump() == comparable(rep).dump());
  }
}

SCENARIO("montecarlo --until-bound stops at a failure, or at the cap", "[cli][stats]") {
  const Sandbox box;
  WHEN("a run inside fails a claim in the first block") {
    const Result r = box.quadsim("montecarlo -q -c fails.json --until-bound 1e-3 --max-n 1000 -o f.json");
    const json u = box.load("f.json")["until_bound"];
    THEN("it stops there, exits 3 like a failing study, and the bound counts the failures") {
      CHECK(r.code == 3);
      CHECK(u["stopped"] == "failure");
      CHECK(u["looks"].size() == 1);
      CHECK(u["looks"][0]["failed_inside"].get<int>() > 0);
      CHECK(box.load("f.json")["n"] == 100);
    }
  }
  WHEN("the bound cannot reach P within --max-n") {
    const Result r = box.quadsim("montecarlo -q -c small.json --until-bound 1e-4 --confidence 0.99 --max-n 250 -o c.json");
    const json rep = box.load("c.json");
    const json& u = rep["until_bound"];
    THEN("the last look is the cap, the bound is not reached and the exit code says so") {
      CHECK(r.code == 3);
      CHECK(u["stopped"] == "cap");
      CHECK(u["bound_reached"] == false);
      REQUIRE(u["looks"].size() == 3);
      CHECK(u["looks"][2]["runs"] == 250);
      CHECK(rep["n"] == 250);
      CHECK(u["confidence"] == 0.99);
      CHECK(u["looks"][2]["upper"].get<double>() ==
            quadsim::verify::sequential_upper(0, u["looks"][2]["inside"], 3, 0.99));
      CHECK(contains(rep["verdict"]["failure_probability_inside"]["text"].get<std::string>(), "(99 %, 0 of "));
    }
  }
}

TEST_CASE("montecarlo --until-bound refuses contradictions and bad numbers, naming the options", "[cli][stats]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -o r.json").code == 0);
  json part = box.load("r.json");
  part["complete"] = false;
  std::ofstream(box.path("p.json")) << part.dump();
  struct Case {
    std::string args, message;
  };
  for (const Case& c : std::vector<Case>{
           {"-c small.json --until-bound 1e-3 --shard 1/2", "--until-bound: not with --shard"},
           {"--resume p.json --until-bound 1e-3", "--until-bound: not with --resume"},
           {"-c small.json --confidence 0.9", "--confidence: needs --until-bound"},
           {"-c small.json --max-n 10", "--max-n: needs --until-bound"},
           {"-c small.json --until-bound 1e-3 -n 10 --max-n 20", "-n/--n and --max-n"},
           {"-c small.json --until-bound 0", "--until-bound: must be a number strictly between 0 and 1"},
           {"-c small.json --until-bound 1", "--until-bound: must be a number strictly between 0 and 1"},
           {"-c small.json --until-bound -0.1", "--until-bound: must be a number"},
           {"-c small.json --until-bound 1e-3x", "--until-bound: must be a number"},
           {"-c small.json --until-bound 1e-3 --confidence 95", "--confidence: must be a number"},
           {"-c small.json --until-bound 1e-3 --max-n 0", "--max-n"}}) {
    INFO(c.args);
    const Result r = box.quadsim("montecarlo " + c.args + " -o x.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, c.message));
    CHECK_FALSE(box.exists("x.json"));
  }
}

TEST_CASE("stability_gate --max-failure-prob fails when the report's bound exceeds P", "[cli][stats]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -q -c small.json -n 300 -o r.json").code == 0);
  const json fp = box.load("r.json")["verdict"]["failure_probability_inside"];
  REQUIRE(fp["k"] == 0);
  const double u = fp["upper"];  // ~1.1e-2 for the ~270 runs inside
  const Result pass = box.shell(gate() + "r.json --max-failure-prob " + std::to_string(u * 1.5));
  CHECK(pass.code == 0);
  CHECK(contains(pass.out, fp["text"].get<std::string>() + ", within --max-failure-prob"));
  const Result fail = box.shell(gate() + "r.json --max-failure-prob " + std::to_string(u / 2));
  CHECK(fail.code == 1);
  CHECK(contains(fail.out, "failure probability bound too high: " + fp["text"].get<std::string>()));
  CHECK(contains(fail.out, "exceeds --max-failure-prob"));
  CHECK(box.shell(gate() + "r.json --max-failure-prob 0").code == 2);
  CHECK(box.shell(gate() + "r.json --max-failure-prob 2e-2 --expect-violation").code == 2);
  // A sequential report is gated on its sequential bound (the valid one), not on the fixed-n one.
  REQUIRE(box.quadsim("montecarlo -q -c small.json --until-bound 0.02 -n 100000 -o b.json").code == 0);
  const json b = box.load("b.json")["verdict"]["failure_probability_inside"];
  const double mid = (b["upper"].get<double>() + b["upper_95"].get<double>()) / 2;
  CHECK(box.shell(gate() + "b.json --max-failure-prob " + std::to_string(mid)).code == 1);
  // An old report without the bound is unusable input for this option (exit 2), not a pass.
  json old = box.load("r.json");
  old["verdict"].erase("failure_probability_inside");
  std::ofstream(box.path("old.json")) << old.dump();
  CHECK(box.shell(gate() + "old.json --max-failure-prob 0.5").code == 2);
  CHECK(box.shell(gate() + "old.json").code == 0);
}

SCENARIO("an interrupted --until-bound study resumes as the sequential study it was", "[cli][stats]") {
  const Sandbox box;
  // Before: --resume flew an interrupted --until-bound study as a fixed-n study of the look it was cut
  // in, without its rule, so its verdict's bound was the fixed-n one.
  REQUIRE(box.quadsim("montecarlo -q -c small.json --until-bound 0.02 --max-n 100000 -o whole.json").code == 0);
  const json whole = box.load("whole.json");
  REQUIRE(whole["until_bound"]["stopped_at_look"] == 3);  // looks after 100, 200 and 400 runs
  GIVEN("the partial report an interrupt in look 3 leaves (runs 0..199 and 300..349 done)") {
    json part = cut_report(whole, [](std::size_t i) { return i < 200 || (i >= 300 && i < 350); });
    json& u = part["until_bound"];
    u["looks"].erase(2);
    u["stopped"] = "interrupted";
    u["stopped_at_look"] = 2;
    std::ofstream(box.path("cut.json.partial.json")) << part.dump(2);
    WHEN("it is resumed") {
      const Result r = box.quadsim("montecarlo --resume cut.json.partial.json -j 2");
      THEN("it flies only the runs it lacks, with the stored rule, and equals the uninterrupted study") {
        CHECK(r.code == 0);
        REQUIRE(box.exists("cut.json"));
        const json done = box.load("cut.json");
        CHECK(done["timing"]["resumed_from"]["runs_taken"] == 250);
        CHECK(contains(r.err, "150 runs flown (250 taken from cut.json.partial.json)"));
        CHECK(contains(r.err, "until-bound: stopped at look 3 (400 runs): bound below the target"));
        CHECK(comparable(done) == comparable(whole));
      }
    }
    WHEN("its stored rule is not a rule") {
      for (const auto& [key, value] : std::vector<std::pair<std::string, json>>{
               {"target", 2.0}, {"confidence", "high"}, {"cap", 0}, {"first_block", 50}}) {
        json bad = part;
        bad["until_bound"][key] = value;
        std::ofstream(box.path("bad.json")) << bad.dump();
        const Result r = box.quadsim("montecarlo --resume bad.json -o x.json");
        INFO(key);
        CHECK(r.code == 2);
        CHECK(contains(r.err, "--resume: bad.json: its until_bound section"));
        CHECK_FALSE(box.exists("x.json"));
      }
    }
  }
  GIVEN("an --until-bound study of 10 s flights interrupted by SIGINT") {
    json doc = box.load("small.json");
    doc["simulation"]["duration"] = 10.0;  // about 2.5 ms a run: the 800 runs take about 2 s on one thread
    std::ofstream(box.path("s10.json")) << doc.dump(2);
    const std::string study = "-c s10.json --until-bound 0.01 --max-n 100000";
    REQUIRE(box.quadsim("montecarlo -q " + study + " -o ref.json").code == 0);
    const Result r = box.shell("(" + quote(kBin) + " montecarlo -q " + study + " -j 1 -o int.json & pid=$!; sleep 0.3; "
                               "kill -INT $pid; wait $pid; echo $? > rc.txt)");
    REQUIRE(slurp(box.path("rc.txt")) == "130\n");
    REQUIRE(box.load("int.json")["until_bound"]["stopped"] == "interrupted");
    WHEN("it is resumed into another file") {
      const Result res = box.quadsim("montecarlo -q --resume int.json -o done.json -j 2");
      THEN("the report equals the uninterrupted one, whatever the interrupt left") {
        CHECK(res.code == 0);
        CHECK(comparable(box.load("done.json")) == comparable(box.load("ref.json")));
        CHECK(box.load("done.json")["until_bound"]["stopped"] == "bound");
      }
    }
  }
}
