// Issues 6 and 14: the stability-proof regression (ctest label "stability"). The shipped default study
// (configs/montecarlo_default.json, as users run it) must satisfy every Theorem 2 claim among the runs
// inside the theorem's assumptions and match the golden aggregates (tools/make_goldens); every claim's
// detector must fire on healthy flights that violate that one claim; the negative controls that break
// the theorem's assumptions must be reported as such.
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
  // The shipped study itself (its own n = 1000), not a private copy with other settings.
  REQUIRE(sh(bin + " montecarlo -q --config " + src + "/configs/montecarlo_default.json -o " + d + "/r.json") == 0);
  CHECK(sh(gate() + d + "/r.json --baseline " + src + "/tests/stability/golden_default_1000.json") == 0);
  const json r = load(d + "/r.json");
  CHECK(r["verdict"]["theorem2_holds_inside_assumptions"] == true);
  CHECK(r["n"] == 1000);
  CHECK(r["verdict"]["status"] == "holds");
  CHECK(r["inside_assumptions"]["count"].get<int>() > 900);  // the study really exercises the theorem
  for (const char* c : {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero", "exponential_decay", "converged"})
    CHECK(r["claims"][c]["judged_inside"].get<int>() > 900);  // ... and judges each claim on most runs
  // The baseline is tied to its configuration: the same report against a golden whose config_hash
  // differs is a mismatch even if the counts agreed.
  json g = load(src + "/tests/stability/golden_default_1000.json");
  g["config_hash"] = "0000000000000000";
  std::ofstream(d + "/g.json") << g.dump();
  CHECK(sh(gate() + d + "/r.json --baseline " + d + "/g.json | grep -q config_hash") == 0);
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
    const int rc = sh(bin + " montecarlo -q --config " + src + "/tests/stability/" + n + ".json -o " + d + "/" + n + ".json");
    // exit 3 exactly when the study's verdict is "fails" (none inside: "inconclusive", exit 0)
    CHECK(rc == (load(d + "/" + n + ".json")["verdict"]["status"] == "fails" ? 3 : 0));
    // The gate must fail on it, and recognise it as a violation in negative-control mode.
    CHECK(sh(gate() + d + "/" + n + ".json > /dev/null") == 1);
    CHECK(sh(gate() + d + "/" + n + ".json --expect-violation > /dev/null") == 0);
  }
  // certify flags the implementation gains.
  CHECK(sh(bin + " certify " + src + "/tests/stability/neg_impl_gains.json -o /dev/null 2>/dev/null") == 3);
  // Body rates far beyond the certified bound: the runs are reported outside the assumptions.
  const int br_rc = sh(bin + " montecarlo -q --config " + src + "/tests/stability/neg_body_rate.json -o " + d + "/br.json");
  REQUIRE((br_rc == 0 || br_rc == 3));
  const json br = load(d + "/br.json");
  CHECK(br["inside_assumptions"]["fraction"].get<double>() < 0.1);
  // And the gate catches a doctored report in which a run inside the assumptions failed a claim.
  json doctored = load(d + "/br.json");
  doctored["claims"]["ud_bounded_away_from_zero"]["fails_inside"] = 1;
  std::ofstream(d + "/doctored.json") << doctored.dump();
  CHECK(sh(gate() + d + "/doctored.json > /dev/null") == 1);
}

namespace {
/// Runs the shipped default study with `checks` merged into its checks section and n runs; returns
/// the report and the gate's stdout and exit code.
struct Control {
  json report;
  std::string gate_output;
  int gate_code = -1;
};
Control run_control(const std::string& dir, const std::string& name, const json& checks, int n) {
  json doc = load(src + "/configs/montecarlo_default.json");
  for (const auto& [k, v] : checks.items()) doc["checks"][k] = v;
  doc["montecarlo"]["n"] = n;
  const std::string cfg = dir + "/" + name + ".json", rep = dir + "/" + name + "_report.json";
  std::ofstream(cfg) << doc.dump();
  Control c;
  const int rc = sh(bin + " montecarlo -q --config " + cfg + " -o " + rep);
  if (rc != 0 && rc != 3) return c;
  c.report = load(rep);
  CHECK(rc == (c.report["verdict"]["status"] == "fails" ? 3 : 0));  // montecarlo's verdict exit code
  const std::string out = dir + "/" + name + "_gate.txt";
  c.gate_code = sh(gate() + rep + " > " + out);
  c.gate_output = quadsim::io::read_text_file(out);
  return c;
}
}  // namespace

// Each Theorem 2 claim's detector must fire on its own: healthy flights (every one `ok`, most of them
// inside the assumptions) that violate only that claim. For ‖u_d‖ and q̃0 the claim threshold is raised
// to a level that some flights really dip below while others stay above, and the ‖ω̃(0)‖ bound keeps the
// default δ = 0.1, q_min = 0.05 (checks.omega_bound_*), so the assumption region does not move with the
// threshold; the decay rate's threshold splits the study the same way. For convergence the threshold
// is one that no flight can meet. Replacing
// any one detector's comparison with `true` makes its scenario fail (checked by hand, issue 14).
SCENARIO("Each Theorem 2 detector fires on healthy flights that violate only its claim", "[stability][detectors]") {
  const std::string d = tmp();
  const int n = 200;
  struct Case {
    const char* claim;
    json checks;
    bool some_hold;  ///< the threshold splits the flights (a real dip) rather than failing all
  };
  const Case cases[] = {
      {"ud_bounded_away_from_zero", {{"min_ud_norm", 2.0}, {"omega_bound_min_ud_norm", 0.1}}, true},
      {"qtilde0_bounded_away_from_zero", {{"min_qtilde0", 0.99995}, {"omega_bound_min_qtilde0", 0.05}}, true},
      // The rate comparison itself: γ_min = 2 1/s splits the study (median fitted rate 1.5 1/s), and the
      // envelope factor is lifted out of reach so that only the rate can fail (the envelope branch has
      // its own test in tests/verify/test_monitor.cpp).
      {"exponential_decay", {{"min_decay_rate", 2.0}, {"decay_envelope_factor", 1e300}}, true},
      {"converged", {{"converged_position", 1e-12}}, false}};
  // One study per case (no Catch sections: each would re-run the loop's studies).
  for (const Case& k : cases) {
    INFO("the default study with the threshold of " << k.claim << " moved: " << k.checks.dump());
    const Control c = run_control(d, k.claim, k.checks, n);
    REQUIRE(c.report.is_object());
    const json& r = c.report;
    // Every flight is healthy and most are inside the assumptions ...
    CHECK(r["complete"] == true);
    CHECK(r["failures"]["ok"] == n);
    CHECK(r["inside_assumptions"]["count"].get<int>() > n * 9 / 10);
    // ... only that claim fails inside them ...
    const json& cl = r["claims"][k.claim];
    CHECK(cl["fails_inside"].get<int>() > 0);
    if (k.some_hold) CHECK(cl["holds_inside"].get<int>() > 0);  // a real dip, not an unreachable bar
    for (const std::string other : {"ud_bounded_away_from_zero", "qtilde0_bounded_away_from_zero",
                                    "exponential_decay", "converged"})
      if (other != k.claim) CHECK(r["claims"][other]["fails_inside"] == 0);
    CHECK(r["verdict"]["status"] == "fails");
    // ... and the gate fails naming that claim, and no other.
    CHECK(c.gate_code == 1);
    CHECK(c.gate_output.find(std::string("FAILED claim ") + k.claim) != std::string::npos);
    std::size_t named = 0;
    for (std::size_t p = 0; (p = c.gate_output.find("FAILED claim ", p)) != std::string::npos; ++p) ++named;
    CHECK(named == 1);
  }
}
