// `montecarlo --importance ce` (issue 17): the report "quadsim.importance/1" and its keys, thread-count
// independence through the binary, the option errors (each named, exit 2, nothing written), and the
// counterexample tool's refusal of a start that violates nothing.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
using nlohmann::json;

namespace {
const std::string kSmallIs = "montecarlo -c small.json --importance ce --is-level-size 40 --is-budget 30 --is-max-levels 2 ";
}

SCENARIO("montecarlo --importance ce writes the importance report, the same for 1 and 2 threads", "[cli][importance]") {
  const Sandbox box;
  const Result r1 = box.quadsim(kSmallIs + "-j 1 -o is1.json");
  INFO(r1.err);
  REQUIRE(r1.code == 0);
  REQUIRE(box.quadsim(kSmallIs + "-j 2 -q -o is2.json").code == 0);
  const json a = box.load("is1.json"), b = box.load("is2.json");
  CHECK(comparable(a) == comparable(b));
  CHECK(a["schema"] == "quadsim.importance/1");
  CHECK(a["seed"] == 1);
  CHECK(a.contains("provenance"));
  CHECK(a["search_space"]["dim"] == 12);
  for (const char* claim : {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero"}) {
    const json& c = a["claims"][claim];
    INFO(claim);
    for (const char* k : {"p", "se", "cv", "interval_95", "upper_95_exact", "hits", "n", "ess", "max_weight", "pareto_k",
                          "pareto_k_tail", "pareto_k_reliable", "pareto_k_weights"})
      CHECK(c["failure_probability"].contains(k));
    CHECK(c["flights"]["total"] == c["flights"]["adaptive"].get<int>() + 30);
    CHECK(c["flights"]["adaptive"].get<int>() == 40 * static_cast<int>(c["levels"].size()));
    CHECK(c["proposal"]["coordinates"].size() == 12);
    CHECK(c["worst"]["initial_state"].contains("attitude"));
  }
  CHECK(contains(r1.out, "ud_bounded_away_from_zero"));  // the table
  CHECK(contains(r1.out, "flights for CV 10 %"));
  // -s changes the estimate's draws.
  REQUIRE(box.quadsim(kSmallIs + "-s 2 -q -o is3.json").code == 0);
  CHECK(box.load("is3.json")["claims"]["ud_bounded_away_from_zero"]["worst"]["u"] !=
        a["claims"]["ud_bounded_away_from_zero"]["worst"]["u"]);
  // --claim selects one.
  REQUIRE(box.quadsim(kSmallIs + "--claim qtilde0_bounded_away_from_zero -q -o is4.json").code == 0);
  CHECK(box.load("is4.json")["claims"].size() == 1);
}

SCENARIO("montecarlo --importance ce: the text warns at Pareto k-hat >= 0.7 - notes 0.5 to 0.7 - is silent below",
         "[cli][importance][pareto_k]") {
  // The claim's threshold raised so that the 1 s flights violate it often (the margin is relative to it):
  // the final stage's 30 weighted hits have a tail of 6 points, whose k-hat lands in each band for these
  // thresholds (seed 1). The text must follow the report's pareto_k, both ways.
  const Sandbox box;
  struct Band {
    const char* threshold;
    double lo, hi;  // the band k-hat is in at this threshold
    const char* line;
  };
  for (const Band& b : {Band{"2.0", 0.7, 1e9, "warning: ud_bounded_away_from_zero: Pareto k-hat"},
                        Band{"3.0", 0.5, 0.7, "note: ud_bounded_away_from_zero: Pareto k-hat"},
                        Band{"5.0", -1e9, 0.5, nullptr}}) {
    INFO("checks.min_ud_norm " << b.threshold);
    const Result r = box.quadsim(kSmallIs + "--claim ud_bounded_away_from_zero --set checks.min_ud_norm=" + b.threshold +
                                 " -j 2 -o pk.json");
    INFO(r.out);
    REQUIRE(r.code == 0);
    const json rep = box.load("pk.json");
    const json& e = rep["claims"]["ud_bounded_away_from_zero"]["failure_probability"];
    REQUIRE(e["pareto_k"].is_number());
    const double k = e["pareto_k"];
    CHECK(k >= b.lo);
    CHECK(k < b.hi);
    CHECK(e["pareto_k_reliable"] == (k < 0.7));
    CHECK(contains(r.out, "Pareto k-hat") == (b.line != nullptr));
    if (b.line) CHECK(contains(r.out, b.line));
  }
}

SCENARIO("montecarlo --importance: bad options are refused, named, before any flight", "[cli][importance]") {
  const Sandbox box;
  struct Bad {
    std::string args, names;
  };
  for (const Bad& b : {Bad{"--importance is", "--importance"}, Bad{"--importance ce --claim attitude_error_bounded", "--claim"},
                       Bad{"--importance ce --claim nope", "--claim"}, Bad{"--is-budget 10", "--is-budget"},
                       Bad{"--importance none --claim ud_bounded_away_from_zero", "--claim"},
                       Bad{"--importance ce --is-budget 1", "--is-budget"}, Bad{"--importance ce --is-rho 0.9", "--is-rho"},
                       Bad{"--importance ce --is-defensive 0", "--is-defensive"},
                       Bad{"--importance ce --is-max-levels 99", "--is-max-levels"},
                       Bad{"--importance ce -n 10", "--importance"}, Bad{"--importance ce --shard 1/2", "--importance"}}) {
    INFO(b.args);
    const Result r = box.quadsim("montecarlo -c small.json " + b.args + " -o bad.json");
    CHECK(r.code == 2);
    CHECK(contains(r.err, b.names));
    CHECK_FALSE(box.exists("bad.json"));
  }
  const Result h = box.quadsim("montecarlo --help");
  CHECK(contains(h.out, "--importance"));
  CHECK(contains(h.out, "cross-entropy"));
  CHECK(contains(h.out, "--is-budget"));
}

SCENARIO("tools/add_counterexample.py refuses a start that violates no claim and writes nothing", "[cli][counterexamples]") {
  const Sandbox box;
  json doc = box.load("small.json");
  doc["simulation"]["duration"] = 10.0;  // long enough to converge: run 0 holds every claim
  std::ofstream(box.path("ten.json")) << doc.dump();
  REQUIRE(box.quadsim("montecarlo -c ten.json -n 2 -q -o mc.json").code == 0);
  const std::string tool = "QUADSIM=" + quote(kBin) + " /usr/bin/python3 " +
                           quote(std::string(QUADSIM_SOURCE_DIR) + "/tools/add_counterexample.py");
  const json rep = box.load("mc.json");
  REQUIRE(rep["runs"]["theorem2_claims_hold"][0] == true);  // run 0 holds every claim (the branch tested)
  const Result r = box.shell(tool + " --montecarlo mc.json --index 0 --out cases");
  CHECK(r.code == 1);
  CHECK(contains(r.err, "not a violation"));
  CHECK_FALSE(box.exists("cases/mc_" + rep["config_hash"].get<std::string>().substr(0, 8) + "_seed1_run0.json"));
  CHECK(box.shell(tool + " --montecarlo mc.json --out cases").code == 2);  // --index missing
}

SCENARIO("montecarlo --importance ce estimates any controller's claims: PX4's recovery against brute force",
         "[cli][importance][claim_sets]") {
  const Sandbox box;
  // The resolved config (its vehicle include read), so that the copy flies from the sandbox.
  const Result shown = box.quadsim("config show " + std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/px4.json");
  REQUIRE(shown.code == 0);
  std::ofstream(box.path("px4.json")) << shown.out;
  GIVEN("the PX4 comparison study, which has no theorem: the default claim is the generic recovered") {
    const Result is = box.quadsim("montecarlo -c px4.json --importance ce --is-level-size 200 --is-budget 400 -o is.json");
    INFO(is.out << is.err);
    REQUIRE(is.code == 0);  // a generic claim's violations are no counterexample: exit 0 even with some inside
    const json rep = box.load("is.json");
    REQUIRE(rep["claims"].contains("recovered"));
    const json& c = rep["claims"]["recovered"];
    CHECK(c["part_of_statement"] == false);
    CHECK(c["violations_seen"]["final_inside"].get<int>() > 0);  // the branch: violations inside, judged no counterexample
    CHECK_FALSE(contains(is.out, "INSIDE"));
    CHECK(rep["violation_inside_found"] == false);
    THEN("its estimate agrees with 1000 plain flights of the same study (|z| < 4: false alarm ~6e-5 if both are normal)") {
      REQUIRE(box.quadsim("montecarlo -c px4.json -n 1000 -q -o mc.json").code == 0);
      const json g = box.load("mc.json")["generic_claims"]["claims"]["recovered"];
      const double n = g["total"].get<double>(), k = g["fails"].get<double>();
      const double p_mc = k / n, se_mc = std::sqrt(std::max(p_mc * (1 - p_mc), 1.0 / n) / n);
      const double p_is = c["failure_probability"]["p"].get<double>(), se_is = c["failure_probability"]["se"].get<double>();
      INFO("IS " << p_is << " +- " << se_is << ", MC " << p_mc << " +- " << se_mc);
      CHECK(k > 0);
      CHECK(std::abs(p_is - p_mc) < 4.0 * std::sqrt(se_is * se_is + se_mc * se_mc));
      // The margin's sign is the verdict's: the worst flight of the estimate is a violation.
      CHECK(c["worst"]["violated"] == true);
      CHECK(c["worst"]["margin"].get<double>() < 0);
    }
  }
  GIVEN("a Kang claim asked of PX4") {
    const Result r = box.quadsim("montecarlo -c px4.json --importance ce --claim ud -o x.json");
    THEN("it is refused, naming --claim and listing PX4's claims") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "--claim"));
      CHECK(contains(r.err, "recovered, tracking_error_bounded"));
      CHECK_FALSE(box.exists("x.json"));
    }
  }
}
