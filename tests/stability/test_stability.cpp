// Issue 6: the stability-proof regression (ctest label "stability"). A Monte-Carlo batch on the paper's
// simulation configuration must satisfy every Theorem 2 claim among the runs inside the theorem's
// assumptions and match the golden aggregates; the negative controls must be reported as violations.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <sys/wait.h>

#include "quadsim/io/config.hpp"

using nlohmann::json;

namespace {
const std::string src = QUADSIM_SOURCE_DIR, bin = QUADSIM_BINARY;
int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }
std::string tmp() {
  char t[] = "/tmp/quadsim_stab_XXXXXX";
  return mkdtemp(t);
}
json load(const std::string& p) { return json::parse(quadsim::io::read_text_file(p)); }
std::string gate() { return "/usr/bin/python3 " + src + "/tools/stability_gate "; }
}  // namespace

SCENARIO("certify passes for the paper's simulation gains", "[stability]") {
  CHECK(sh(bin + " certify " + src + "/configs/montecarlo_default.json -o /dev/null 2>/dev/null") == 0);
  CHECK(sh(bin + " certify " + src + "/tests/stability/position_200.json -o /dev/null 2>/dev/null") == 0);
}

SCENARIO("Theorem 2 holds over 1000 random starts (velocity mode) and matches the golden report", "[stability]") {
  const std::string d = tmp();
  REQUIRE(sh(bin + " montecarlo -q --config " + src + "/tests/stability/default_1000.json -o " + d + "/r.json") == 0);
  CHECK(sh(gate() + d + "/r.json --baseline " + src + "/tests/stability/golden_default_1000.json") == 0);
  const json r = load(d + "/r.json");
  CHECK(r["verdict"]["theorem2_holds_inside_assumptions"] == true);
  CHECK(r["inside_assumptions"]["count"].get<int>() > 900);  // the study really exercises the theorem
  // The baseline comparison can fail: another study's golden does not match.
  CHECK(sh(gate() + d + "/r.json --baseline " + src + "/tests/stability/golden_position_200.json > /dev/null") == 1);
}

SCENARIO("Theorem 2 holds over 200 random starts in position mode K_i = 2 I", "[stability]") {
  const std::string d = tmp();
  REQUIRE(sh(bin + " montecarlo -q --config " + src + "/tests/stability/position_200.json -o " + d + "/r.json") == 0);
  CHECK(sh(gate() + d + "/r.json --baseline " + src + "/tests/stability/golden_position_200.json") == 0);
}

SCENARIO("Negative controls are reported as violations", "[stability]") {
  const std::string d = tmp();
  for (const char* n : {"neg_impl_gains", "neg_inverted_no_dt", "neg_paper_mode", "neg_destabilising_gain"}) {
    INFO(n);
    REQUIRE(sh(bin + " montecarlo -q --config " + src + "/tests/stability/" + n + ".json -o " + d + "/" + n + ".json") == 0);
    // The gate must fail on it, and recognise it as a violation in negative-control mode.
    CHECK(sh(gate() + d + "/" + n + ".json > /dev/null") == 1);
    CHECK(sh(gate() + d + "/" + n + ".json --expect-violation > /dev/null") == 0);
  }
  // certify flags the implementation gains.
  CHECK(sh(bin + " certify " + src + "/tests/stability/neg_impl_gains.json -o /dev/null 2>/dev/null") == 3);
  // Body rates far beyond the certified bound: the runs are reported outside the assumptions.
  REQUIRE(sh(bin + " montecarlo -q --config " + src + "/tests/stability/neg_body_rate.json -o " + d + "/br.json") == 0);
  const json br = load(d + "/br.json");
  CHECK(br["inside_assumptions"]["fraction"].get<double>() < 0.1);
  // And the gate catches a doctored report in which a run inside the assumptions failed a claim.
  json doctored = load(d + "/br.json");
  doctored["claims"]["ud_bounded_away_from_zero"]["holds_inside"] = 0;
  std::ofstream(d + "/doctored.json") << doctored.dump();
  CHECK(sh(gate() + d + "/doctored.json > /dev/null") == 1);
}
