// `quadsim falsify` end to end: a real search that finds a ‖u_d‖ violation on the default study, its
// report, the replay of its best flight by `quadsim run --replay`, determinism across thread counts,
// --inside-only, the rate refinement of the best flight, and the usage errors (exit 2, option named,
// nothing written).
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>

#include "quadsim/montecarlo/batch.hpp"
#include "sandbox.hpp"

using namespace quadsim_test_cli;

SCENARIO("falsify finds a |u_d| violation on the default study and run --replay reproduces it", "[cli][falsify]") {
  Sandbox box;
  // The embedded default study (10 s CVODE flights), the default method, seed 1: docs/performance.md
  // "Falsification" has it among the 10 seeds of the benchmark.
  const Result r = box.quadsim("falsify --claim ud_bounded_away_from_zero --budget 500 -s 1 -j 2 -o out/f.json");
  INFO(r.out << r.err);
  REQUIRE(r.code == 3);  // a violation found
  const json rep = box.load("out/f.json");
  CHECK(rep["schema"] == "quadsim.falsify/1");
  CHECK(rep["complete"] == true);
  CHECK(rep["violation_found"] == true);
  const std::uint64_t first = rep["flights_to_first_violation"].get<std::uint64_t>();
  CHECK(first <= 500);
  CHECK(rep["flights_used"] == first);  // it stops at the first violation
  // The default method's first phase flies Halton batches: the rest of the violating batch is flown, not used.
  CHECK(rep["flights_flown"].get<std::uint64_t>() >= first);
  CHECK(contains(rep["flights_counting"].get<std::string>(), "flown but not used"));
  CHECK(rep["stopped"] == "violation");
  CHECK(rep["history"]["best_margin"].size() == first);
  CHECK(rep["search_space"]["dim"] == 12);
  const json& best = rep["best"];
  CHECK(best["evaluation"] == first);
  CHECK(best["verdict"] == "fails");  // the monitor's verdict, not the margin's sign alone
  CHECK(best["status"] == "ok");
  CHECK(best["margin"].get<double>() < 0);
  CHECK(best["margin"].get<double>() ==
        Approx((best["value"].get<double>() - best["threshold"].get<double>()) / best["threshold"].get<double>()));
  CHECK(best["u"].size() == 12);
  CHECK(contains(best["replay"].get<std::string>(), "quadsim run --replay out/f.json"));
  CHECK(contains(r.out, "violation (ud_bounded_away_from_zero) at flight " + std::to_string(first)));
  // Rate refinement of the best flight (default K = 3). Its start is outside the assumptions; outside
  // ‖u_d‖ violations persist under refinement (every such case of the corpus: tests/montecarlo/
  // test_rate_refinement.cpp), so this one must too.
  const json& rr = rep["rate_refinement"];
  REQUIRE(rr.is_object());
  CHECK(rr["levels"] == 3);
  CHECK(rr["rates_hz"] == json::array({400.0, 800.0, 1600.0, 3200.0}));
  REQUIRE(rr["per_rate"].size() == 4);
  CHECK(rr["per_rate"][0]["margin"] == best["margin"]);  // the base rate is the best flight flown again
  CHECK(rr["per_rate"][0]["value"] == best["value"]);
  for (const json& p : rr["per_rate"]) {
    CHECK(p["threshold"] == best["threshold"]);  // the config's checks at every rate
    CHECK(p["assumptions"] == "outside");
    CHECK(p["verdict"] == "fails");
  }
  CHECK(rr["kind"] == "persists");
  CHECK_FALSE(rr["reason"].get<std::string>().empty());
  CHECK(rr["complete"] == true);
  CHECK(rep["continuous_time_counterexample"] == false);  // not --inside-only
  CHECK(contains(r.out, "rate refinement: fails at 400, 800, 1600, 3200 Hz: persists at 3200 Hz"));

  WHEN("the best flight is replayed with the report's command") {
    const Result p = box.quadsim("run --replay out/f.json -o out/falsify_best");
    INFO(p.out << p.err);
    REQUIRE(p.code == 0);  // the flight ends ok
    const json s = box.load("out/falsify_best/summary.json");
    THEN("it is the same flight: the same claim value to the bit, and the verdict fails") {
      CHECK(s["claims"]["ud_bounded_away_from_zero"]["verdict"] == "fails");
      CHECK(s["claims"]["ud_bounded_away_from_zero"]["value"].get<double>() == best["value"].get<double>());
      CHECK(s["claims"]["theorem2_assumptions"]["status"] == best["assumptions"]);
      CHECK(s["replay"]["best_flight"] == true);
    }
  }
  WHEN("--index is given for a falsify report") {
    const Result p = box.quadsim("run --replay out/f.json --index 0 -o out/x");
    THEN("it is refused, naming --index") {
      CHECK(p.code == 2);
      CHECK(contains(p.err, "--index"));
      CHECK_FALSE(box.exists("out/x/summary.json"));
    }
  }
}

SCENARIO("A falsify report depends on the seed and options, not on the threads", "[cli][falsify][determinism]") {
  Sandbox box;  // small.json: 1 s RK4 flights
  for (const char* j : {"1", "3"})
    REQUIRE(box.quadsim(std::string("falsify small.json --claim qtilde0_bounded_away_from_zero --continue --budget 60 -s 4 -j ") +
                        j + " -q -o r" + j + ".json").code <= 3);
  json a = box.load("r1.json"), b = box.load("r3.json");
  CHECK(a["flights_used"] == 60);
  CHECK(a["flights_flown"] == 60);
  // The best flight's refinement is part of what must not depend on -j. Its q̃0 collapse is the hold's, as
  // it is for 22 of the corpus's 23 q̃0 cases at 3200 Hz (the other, run 123683, holds from 6400 Hz).
  REQUIRE(a["rate_refinement"].is_object());
  REQUIRE(a["rate_refinement"]["per_rate"][0]["verdict"] == "fails");
  CHECK(a["rate_refinement"]["kind"] == "sampled_data");
  for (json* r : {&a, &b}) {
    r->erase("timing");
    r->erase("provenance");
    (*r)["best"].erase("replay");
  }
  CHECK(a == b);
  CHECK(a["parallel_starts"] == 1);
  CHECK(a["batches"].get<int>() > 12);  // the Halton start, then one flight per Subplex step

  WHEN("the default's Subplex runs go in lockstep, --parallel-starts 3, on 1 and 3 threads") {
    for (const char* j : {"1", "3"})
      REQUIRE(box.quadsim(std::string("falsify small.json --claim qtilde0_bounded_away_from_zero --continue --budget 60 -s 4 "
                                      "--parallel-starts 3 -j ") + j + " -q -o p" + j + ".json").code <= 3);
    json c = box.load("p1.json"), d = box.load("p3.json");
    for (json* r : {&c, &d}) {
      r->erase("timing");
      r->erase("provenance");
      (*r)["best"].erase("replay");
    }
    THEN("the reports are identical, record K, and the 48 flights after the start took a third of the batches") {
      CHECK(c == d);
      CHECK(c["parallel_starts"] == 3);
      CHECK(c["flights_used"] == 60);
      CHECK(c["batches"] == 1 + 48 / 3);
      CHECK(c["history"]["best_margin"] != a["history"]["best_margin"]);  // another search than K = 1
    }
  }
}

SCENARIO("falsify --inside-only spends its budget and reports a flight inside the assumptions", "[cli][falsify]") {
  Sandbox box;
  const Result r = box.quadsim("falsify small.json --claim ud_bounded_away_from_zero --inside-only --budget 40 -q -o in.json");
  REQUIRE((r.code == 0 || r.code == 3));
  const json rep = box.load("in.json");
  CHECK(rep["inside_only"] == true);
  CHECK(rep["flights_used"] == 40);
  CHECK(rep["stopped"] == "budget");
  REQUIRE(rep["best"].is_object());
  CHECK(rep["best"]["assumptions"] == "inside");
  const json& in = rep["by_assumptions"]["inside"];
  CHECK(in["flights"].get<int>() + rep["by_assumptions"]["outside"]["flights"].get<int>() +
            rep["by_assumptions"]["unknown"]["flights"].get<int>() == 40);
  CHECK(rep["best"]["margin"] == in["lowest_margin"]);
  CHECK((r.code == 3) == rep["counterexample_to_theorem2"].get<bool>());
  // The refinement runs exactly when the best inside flight violates the claim.
  CHECK(rep["rate_refinement"].is_object() == (r.code == 3));
  CHECK(rep["continuous_time_counterexample"] ==
        (r.code == 3 && rep["rate_refinement"]["kind"] == "persists"));
}

SCENARIO("falsify --refine-rate sets the refinement's levels, 0 turns it off", "[cli][falsify]") {
  Sandbox box;  // fails.json: converged_position 1e-12, so the first flight violates `converged`
  GIVEN("a search that violates at once") {
    WHEN("--refine-rate 1 is given") {
      const Result r = box.quadsim("falsify fails.json --claim converged --budget 2 --refine-rate 1 -o one.json");
      INFO(r.out << r.err);
      REQUIRE(r.code == 3);
      const json rep = box.load("one.json");
      REQUIRE(rep["best"]["verdict"] == "fails");
      THEN("two rates are flown and classified") {
        const json& rr = rep["rate_refinement"];
        REQUIRE(rr.is_object());
        CHECK(rr["levels"] == 1);
        CHECK(rr["rates_hz"] == json::array({400.0, 800.0}));
        CHECK(rr["per_rate"].size() == 2);
        CHECK((rr["kind"] == "sampled_data" || rr["kind"] == "persists" || rr["kind"] == "inconclusive"));
        CHECK(contains(r.out, "rate refinement: "));
      }
    }
    WHEN("--refine-rate 0 is given") {
      const Result r = box.quadsim("falsify fails.json --claim converged --budget 2 --refine-rate 0 -o zero.json");
      REQUIRE(r.code == 3);
      const json rep = box.load("zero.json");
      REQUIRE(rep["best"]["verdict"] == "fails");
      THEN("the keys are there, the refinement null and nothing printed of it") {
        REQUIRE(rep.contains("rate_refinement"));
        CHECK(rep["rate_refinement"].is_null());
        CHECK(rep["continuous_time_counterexample"] == false);
        CHECK_FALSE(contains(r.out, "rate refinement"));
      }
    }
  }
}

SCENARIO("falsify refuses bad options before flying, naming them", "[cli][falsify]") {
  Sandbox box;
  const struct {
    const char* args;
    const char* named;
  } cases[] = {
      {"falsify small.json --claim nope -o f.json", "--claim"},
      {"falsify small.json --claim converged --method annealing -o f.json", "--method"},
      {"falsify small.json --claim converged --budget 0 -o f.json", "--budget"},
      {"falsify small.json --claim converged --seed -3 -o f.json", "--seed"},
      {"falsify small.json --claim converged -j 0 -o f.json", "--threads"},
      {"falsify small.json --claim converged -o .", "--output"},
      {"falsify small.json -o f.json", "--claim"},
      {"falsify small.json --claim converged --parallel-starts 0 -o f.json", "--parallel-starts"},
      {"falsify small.json --claim converged --parallel-starts 65 -o f.json", "--parallel-starts"},
      {"falsify small.json --claim converged --parallel-starts two -o f.json", "--parallel-starts"},
      {"falsify small.json --claim converged --method uniform --parallel-starts 2 -o f.json", "--parallel-starts"},
      {"falsify small.json --claim converged --refine-rate 7 -o f.json", "--refine-rate"},
      {"falsify small.json --claim converged --refine-rate -1 -o f.json", "--refine-rate"},
      {"falsify small.json --claim converged --refine-rate 2.5 -o f.json", "--refine-rate"},
      {"falsify small.json --claim converged --refine-rate x -o f.json", "--refine-rate"},
      // 20 kHz x 2^3 is above the controller's 1e5 Hz limit: refused before any flight.
      {"falsify small.json --claim converged --set controller.rate_hz=20000 --refine-rate 3 -o f.json", "--refine-rate"},
  };
  for (const auto& c : cases) {
    const Result r = box.quadsim(c.args);
    INFO(c.args << "\n" << r.err);
    CHECK(r.code == 2);
    CHECK(contains(r.err, c.named));
    CHECK_FALSE(box.exists("f.json"));
  }
  THEN("--help teaches the claims, the methods and the margin") {
    const Result h = box.quadsim("falsify --help");
    CHECK(h.code == 0);
    for (const char* word : {"ud_bounded_away_from_zero", "nelder-mead", "cross-entropy", "margin", "--inside-only", "Exit codes",
                             "--refine-rate", "sampled_data", "persists"})
      CHECK(contains(h.out, word));
  }
}

SCENARIO("falsify searches any controller's claim set and the generic claims, and refuses a claim outside the set",
         "[cli][falsify][claim_sets]") {
  Sandbox box;
  // The resolved config (its vehicle include read), so that the copy flies from the sandbox.
  const Result shown = box.quadsim("config show " + std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/lee.json");
  REQUIRE(shown.code == 0);
  json lee = json::parse(shown.out);
  lee["simulation"]["duration"] = 6.0;
  lee["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  std::ofstream(box.path("lee.json")) << lee.dump(2);
  GIVEN("Lee's Prop. 1 claim and the generic tracking claim") {
    for (const char* claim : {"attitude_error_bounded", "tracking_error_bounded"}) {
      const Result r = box.quadsim(std::string("falsify -c lee.json --claim ") + claim +
                                   " --budget 40 -s 1 -j 2 --refine-rate 0 -o out/" + claim + ".json");
      INFO(r.out << r.err);
      THEN(std::string(claim) + ": a search runs and its best flight has a margin of the verdict's sign") {
        REQUIRE((r.code == 0 || r.code == 3));
        const json rep = box.load(std::string("out/") + claim + ".json");
        CHECK(rep["claim"] == claim);
        const json& best = rep["best"];
        REQUIRE(best.is_object());
        const double m = best["margin"].get<double>();
        CHECK((best["verdict"] == "fails") == (m < 0));
        if (best["verdict"] == "fails" && std::isfinite(m)) CHECK(r.code == 3);
      }
    }
  }
  GIVEN("a Kang claim asked of the Lee controller") {
    const Result r = box.quadsim("falsify -c lee.json --claim ud_bounded_away_from_zero --budget 10 -o out/x.json");
    THEN("exit 2, naming the option and listing Lee's set, nothing written") {
      CHECK(r.code == 2);
      CHECK(contains(r.err, "--claim"));
      CHECK(contains(r.err, "is not in this controller's claim set"));
      CHECK(contains(r.err, "attitude_error_bounded"));
      CHECK_FALSE(box.exists("out/x.json"));
    }
  }
}
