// `quadsim margin` on flights: the known answer of Theorem 2's gain condition (η λ_u k_q > 4c², a closed
// form in k_q), a point's counts equal to the montecarlo study its replay command flies, independence of
// the thread count, and the refusals and bad options (exit codes, the option named, nothing written).
#include <catch2/catch.hpp>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
using nlohmann::json;

namespace {
json without_provenance(json rep) {
  rep.erase("provenance");
  return rep;
}
}  // namespace

SCENARIO("margin: on k_q against the gain condition the bracket lands on the closed-form boundary", "[cli][margin]") {
  const Sandbox box;
  // The boundary from certify's own numbers: the condition is η λ_u k_q > 4c², and c, η do not depend on
  // k_q (they are P's, from K_v, K_x and Q), so k_q* = 4c² / (η λ_u).
  REQUIRE(box.quadsim("certify small.json -o cert.json").code == 0);
  const json cert = box.load("cert.json");
  const json cfg = box.load("small.json");
  const double c = cert["c"], eta = cert["eta"], lambda_u = cfg["controller"]["lambda_u"];
  const double kq_star = 4 * c * c / (eta * lambda_u);
  // Each point's runs all agree (the assumption is the config's), so 16 runs decide a point at level 0.5.
  const Result r = box.quadsim("margin small.json --vary controller.k_q=0.2:3 --claim assumption:gain_condition --level 0.5 "
                               "--first-batch 16 --max-runs 16 --rel-tol 0.001 -j 2 -q -o m.json");
  REQUIRE(r.code == 0);
  const json m = box.load("m.json");
  REQUIRE(m["schema"] == "quadsim.margin/1");
  REQUIRE(m["status"] == "found");
  const double lo = m["critical"]["lo"], hi = m["critical"]["hi"];
  CHECK(lo <= kq_star);
  CHECK(kq_star <= hi);
  CHECK(hi - lo <= 0.001 * 0.5 * (lo + hi));
  CHECK_FALSE(m["increasing"].get<bool>());  // the condition fails (the "failure") below k_q*
  for (const auto& p : m["points"]) {
    INFO("k_q " << p["value"]);
    CHECK(p["failures"] == (p["value"].get<double>() < kq_star ? 16 : 0));
  }
  AND_THEN("the report does not depend on the thread count") {
    REQUIRE(box.quadsim("margin small.json --vary controller.k_q=0.2:3 --claim assumption:gain_condition --level 0.5 "
                        "--first-batch 16 --max-runs 16 --rel-tol 0.001 -j 1 -q -o m1.json").code == 0);
    CHECK(without_provenance(box.load("m1.json")) == without_provenance(m));
  }
}

SCENARIO("margin: a point's failures are those of the montecarlo study its replay command flies", "[cli][margin]") {
  const Sandbox box;
  const Result r = box.quadsim("margin small.json --vary controller.rate_hz=5:400 --log --grid 1 --claim status "
                               "--first-batch 10 --max-runs 40 --level 0.5 -q -o m.json");
  REQUIRE(r.code == 0);
  const json m = box.load("m.json");
  REQUIRE(m["critical"].is_object());
  bool some_failures = false;
  for (const auto& p : m["points"]) {
    const double rate = p["value"];
    CHECK(rate == std::round(rate));  // --grid 1
    if (p["failures"] == 0 || p["failures"] == p["runs"]) continue;
    some_failures = true;
    INFO("rate " << rate);
    const std::string cmd = p["replay"];
    REQUIRE(cmd.rfind("quadsim montecarlo ", 0) == 0);
    box.quadsim(cmd.substr(8) + " -q");
    const json mc = box.load("margin_point.json");
    CHECK(mc["n"] == p["runs"]);
    const json& f = mc["failures"];
    CHECK(f["diverged"].get<int>() + f["controller_failure"].get<int>() + f["solver_failure"].get<int>() +
              f.value("crashed", 0) == p["failures"].get<int>());
    break;
  }
  CHECK(some_failures);
}

SCENARIO("margin: refusals are reports with exit 3, bad options exit 2 naming the option and nothing is written", "[cli][margin]") {
  const Sandbox box;
  GIVEN("a bracket in which every flight ends ok") {
    const Result r = box.quadsim("margin small.json --vary controller.rate_hz=200:400 --claim status --first-batch 10 "
                                 "--max-runs 20 --level 0.5 -q -o m.json");
    CHECK(r.code == 3);
    const json m = box.load("m.json");
    CHECK(m["status"] == "no_crossing");
    CHECK(m["critical"].is_null());
    CHECK(m["statement"].get<std::string>().find("no bracket") == 0);
  }
  for (const auto& [args, option] : std::vector<std::pair<std::string, std::string>>{
           {"--vary controller.rate_hz=400 --claim status", "--vary"},
           {"--vary controller.rate_hz=400:200 --claim status", "--vary"},
           {"--vary controller.rate_hz=a:200 --claim status", "--vary"},
           {"--vary controller.rate_hz=0:400 --claim status", "--vary"},  // 0 Hz is no valid config
           {"--vary controller.rate_hz=100:400", "--claim"},
           {"--vary controller.rate_hz=100:400 --claim tracking", "--claim"},
           {"--vary controller.rate_hz=100:400 --claim assumption:gains", "--claim"},
           {"--vary controller.rate_hz=100:400 --claim status --inside", "--inside"},
           {"--vary controller.rate_hz=100:400 --claim recovered --inside", "--inside"},
           {"--vary controller.k_q=-1:2 --claim status --log", "--log"},
           {"--vary controller.k_q=-1:2 --claim status", "--abs-tol"},
           {"--vary controller.rate_hz=100:400 --claim status --level 1.5", "--level"},
           {"--vary controller.rate_hz=100:400 --claim status --max-runs 5", "--max-runs"},
           {"--vary controller.rate_hz=100:400 --claim status --scan 4 --max-points 3", "--max-points"},
           {"--vary controller.ratehz=100:400 --claim status", "ratehz"}}) {
    INFO(args);
    const Result r = box.quadsim("margin small.json " + args + " -q -o x.json");
    CHECK(r.code == 2);
    CHECK(r.err.find(option) != std::string::npos);
    CHECK_FALSE(fs::exists(box.path("x.json")));
  }
}

SCENARIO("montecarlo: violations inside are refined in rate and the verdict says whose they are", "[cli][refinement]") {
  const Sandbox box;
  GIVEN("the default study at 26 Hz: its violations inside are effects of the hold") {
    REQUIRE(box.quadsim("montecarlo --set controller.rate_hz=26 -n 200 -q -o r.json").code == 3);
    const json r = box.load("r.json");
    REQUIRE(r.contains("rate_refinement"));
    const json& x = r["rate_refinement"];
    const std::uint64_t violations = r["verdict"]["runs_inside_with_a_failed_claim"];
    REQUIRE(violations > 0);
    CHECK(x["violations_inside"] == violations);
    CHECK(x["refined"] == std::min<std::uint64_t>(violations, 20));
    CHECK(x["counts"]["sampled_data"] == x["refined"]);
    CHECK(x["continuous_time"] == (violations <= 20 ? "holds" : "inconclusive"));
    CHECK(r["verdict"]["rate_refinement"] == x["text"]);
    for (const auto& run : x["runs"]) {
      CHECK(run["pattern"].get<std::string>().find("at 26 Hz") != std::string::npos);
    }
    AND_THEN("without refinement the report is the same but for the refinement") {
      REQUIRE(box.quadsim("montecarlo --set controller.rate_hz=26 -n 200 -q --refine-rate 0 -o off.json").code == 3);
      json a = r, b = box.load("off.json");
      a.erase("rate_refinement");
      a["verdict"].erase("rate_refinement");
      for (json* j : {&a, &b}) {
        j->erase("provenance");
        j->erase("timing");
        j->erase("worst_runs");  // its replay commands name the report file
      }
      CHECK(a == b);
    }
    AND_THEN("at most --refine-max are refined, and then the reading is inconclusive") {
      REQUIRE(box.quadsim("montecarlo --set controller.rate_hz=26 -n 200 -q --refine-max 2 -o two.json").code == 3);
      const json t = box.load("two.json")["rate_refinement"];
      CHECK(t["refined"] == 2);
      CHECK(t["continuous_time"] == "inconclusive");
      CHECK(t["runs"][0] == x["runs"][0]);
    }
    AND_THEN("three shards merge to the same refinement") {
      for (int k = 1; k <= 3; ++k)
        REQUIRE(box.quadsim("montecarlo --set controller.rate_hz=26 -n 200 -q --shard " + std::to_string(k) + "/3 -o s" +
                            std::to_string(k) + ".json").code != 2);
      box.quadsim("merge s1.json s2.json s3.json -o m.json");
      const json m = box.load("m.json");
      CHECK(m["rate_refinement"] == x);
      CHECK(m["verdict"]["rate_refinement"] == x["text"]);
    }
  }
  GIVEN("a convergence threshold no flight meets at any rate: the violations persist") {
    REQUIRE(box.quadsim("montecarlo -c fails.json -q -o f.json").code == 3);
    const json x = box.load("f.json")["rate_refinement"];
    CHECK(x["continuous_time"] == "fails");
    CHECK(x["counts"]["persists"].get<int>() > 0);
  }
  GIVEN("a study with no violation inside: no refinement section at all") {
    REQUIRE(box.quadsim("montecarlo -c small.json -q -o ok.json").code == 0);
    CHECK_FALSE(box.load("ok.json").contains("rate_refinement"));
  }
  GIVEN("a bad --refine-rate") {
    const Result r = box.quadsim("montecarlo -c small.json -q --refine-rate 7 -o bad.json");
    CHECK(r.code == 2);
    CHECK(r.err.find("--refine-rate") != std::string::npos);
    CHECK_FALSE(fs::exists(box.path("bad.json")));
  }
}

SCENARIO("margin: Kang's mass-error margin for `recovered` lands on velocity mode's closed-form offset", "[cli][margin]") {
  // Velocity mode settles where K_x x~ = g (1 − f), f = true mass / nominal (the controller's thrust is
  // m_nom ||u_d||), so the final position error is g (f − 1) / K_x and `recovered` (0.1 m) fails for
  // f > 1 + 0.1 K_x / g = 1.0408 (K_x = 4, g = 9.806): every run, whatever its start, once it has settled.
  const Sandbox box;
  const fs::path cfg = fs::path(QUADSIM_SOURCE_DIR) / "configs/compare/kang_dt.json";
  const Result r = box.quadsim("margin " + cfg.string() + " --vary model_error.mass=1:1.2 --claim recovered --level 0.5 "
                               "--first-batch 16 --max-runs 16 --rel-tol 0.0005 -q -o m.json");
  REQUIRE(r.code == 0);
  const json m = box.load("m.json");
  REQUIRE(m["status"] == "found");
  const double f_star = 1.0 + 0.1 * 4.0 / 9.806;
  CHECK(m["critical"]["lo"].get<double>() <= f_star);
  CHECK(f_star <= m["critical"]["hi"].get<double>());
  CHECK(m["increasing"].get<bool>());
}
