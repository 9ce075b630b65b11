// `quadsim show REPORT`: every report kind read back as its command prints it, --json without the bulk,
// and a file that is not a report refused naming it.
#include <catch2/catch.hpp>

#include "sandbox.hpp"

using namespace quadsim_test_cli;
using nlohmann::json;

SCENARIO("show: each report kind is printed, and --json leaves out the per-run table", "[cli][show]") {
  const Sandbox box;
  REQUIRE(box.quadsim("montecarlo -c fails.json -q -o mc.json").code == 3);
  const Result s = box.quadsim("show mc.json");
  REQUIRE(s.code == 0);
  for (const char* part : {"runs by status", "failed claims, worst run of each", "quadsim run --replay mc.json --index",
                           "margins of the", "rate refinement:", "distributions over the finished runs", "min_ud_norm"}) {
    INFO(part);
    CHECK(s.out.find(part) != std::string::npos);
  }
  const Result j = box.quadsim("show mc.json --json");
  REQUIRE(j.code == 0);
  const json slim = json::parse(j.out);
  CHECK_FALSE(slim.contains("runs"));
  CHECK_FALSE(slim.contains("config"));
  CHECK(slim["verdict"] == box.load("mc.json")["verdict"]);

  REQUIRE(box.quadsim("sweep small.json --vary 'controller.rate_hz=[25,400]' -n 4 -q -o sw.json").code == 0);
  const Result sw = box.quadsim("show sw.json");
  CHECK(sw.out.find("controller.rate_hz") != std::string::npos);
  // 25 Hz fails claims in this sweep: its worst runs are named, with the point's replay command.
  CHECK(sw.out.find("worst runs per point") != std::string::npos);
  CHECK(sw.out.find("--set controller.rate_hz=25 -n 4") != std::string::npos);
  REQUIRE(box.quadsim("margin small.json --vary controller.rate_hz=5:400 --log --grid 1 --claim status --first-batch 10 "
                      "--max-runs 20 --level 0.5 -q -o m.json").code == 0);
  CHECK(box.quadsim("show m.json").out.find("critical controller.rate_hz in [") != std::string::npos);
  REQUIRE(box.quadsim("falsify small.json --claim ud --budget 8 -q -o f.json").code != 2);
  CHECK(box.quadsim("show f.json").out.find("falsify: claim ud_bounded_away_from_zero") != std::string::npos);
  REQUIRE(box.quadsim("compare small.json fails.json -n 3 -q -o c.json").code != 2);
  CHECK(box.quadsim("show c.json").out.find("sampled starts") != std::string::npos);

  AND_THEN("a file that is not a report is refused naming it") {
    REQUIRE(box.quadsim("certify small.json -o cert.json").code == 0);
    const Result bad = box.quadsim("show cert.json");
    CHECK(bad.code == 2);
    CHECK(bad.err.find("cert.json") != std::string::npos);
    CHECK(bad.err.find("quadsim.certificate/1") != std::string::npos);
    CHECK(box.quadsim("show missing.json").code == 2);
  }
}
