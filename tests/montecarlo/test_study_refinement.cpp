// The study's rate refinement as pure functions: which runs are refined (inside, a claim of the statement
// failed, the first max_runs by index), and the section's reading from the refined runs' kinds.
#include <catch2/catch.hpp>

#include "quadsim/montecarlo/study_refinement.hpp"

using namespace quadsim::montecarlo;
using quadsim::verify::Outcome;
using quadsim::verify::Tristate;
using nlohmann::json;

namespace {
RunRecord record(std::uint64_t index, int failed_claim, Tristate inside) {
  RunRecord r;
  r.index = index;
  r.done = true;
  r.status = "ok";
  r.claim_count = 5;
  r.theorem_mask = 0b10111;
  for (int c = 0; c < 5; ++c) {
    r.claim[c] = c == failed_claim ? Outcome::Fails : Outcome::Holds;
    r.claim_assumptions[c] = inside;
  }
  r.assumptions = inside;
  return r;
}

json run(std::uint64_t index, const char* kind) { return {{"index", index}, {"claim", "converged"}, {"kind", kind}}; }
}  // namespace

SCENARIO("study refinement: the runs refined are the first violations inside, by index", "[refinement]") {
  const std::vector<RunRecord> records = {
      record(0, -1, Tristate::True),   // holds
      record(1, 4, Tristate::True),    // converged fails inside
      record(2, 3, Tristate::True),    // lyapunov fails: not a claim of the statement (mask bit 3 clear)
      record(3, 1, Tristate::False),   // fails outside
      record(4, 0, Tristate::True),    // ud fails inside
      record(5, 2, Tristate::True)};   // decay fails inside
  const auto all = violations_to_refine(records, 20);
  REQUIRE(all.size() == 3);
  CHECK(all[0] == std::pair<std::uint64_t, int>{1, 4});
  CHECK(all[1] == std::pair<std::uint64_t, int>{4, 0});
  CHECK(all[2] == std::pair<std::uint64_t, int>{5, 2});
  CHECK(violations_to_refine(records, 2).size() == 2);
}

SCENARIO("study refinement: the continuous-time reading from the kinds", "[refinement]") {
  GIVEN("every violation refined and every one sampled_data") {
    const json s = refinement_section(json::array({run(9, "sampled_data"), run(3, "sampled_data")}), 2, 3, 20, 25.0, true);
    CHECK(s["continuous_time"] == "holds");
    CHECK(s["runs"][0]["index"] == 3);  // sorted by index
    CHECK(s["rates_hz"] == json::array({25.0, 50.0, 100.0, 200.0}));
    CHECK(s["text"].get<std::string>().find("every one of the 2 runs") == 0);
  }
  GIVEN("one persists") {
    const json s = refinement_section(json::array({run(1, "sampled_data"), run(2, "persists")}), 2, 3, 20, 25.0, true);
    CHECK(s["continuous_time"] == "fails");
    CHECK(s["counts"]["persists"] == 1);
  }
  GIVEN("fewer refined than violations, an inconclusive one, or an interrupted refinement") {
    CHECK(refinement_section(json::array({run(1, "sampled_data")}), 2, 3, 20, 25.0, true)["continuous_time"] ==
          "inconclusive");
    CHECK(refinement_section(json::array({run(1, "sampled_data"), run(2, "inconclusive")}), 2, 3, 20, 25.0, true)
              ["continuous_time"] == "inconclusive");
    CHECK(refinement_section(json::array({run(1, "sampled_data")}), 1, 3, 20, 25.0, false)["continuous_time"] ==
          "inconclusive");
  }
  GIVEN("more runs listed than max_runs (a merge of shards): the first max_runs by index are kept") {
    const json s = refinement_section(json::array({run(7, "persists"), run(2, "sampled_data"), run(5, "sampled_data")}),
                                      9, 3, 2, 25.0, true);
    CHECK(s["refined"] == 2);
    CHECK(s["runs"][1]["index"] == 5);
    CHECK(s["continuous_time"] == "inconclusive");  // run 7's persistence is past the cut
  }
}
