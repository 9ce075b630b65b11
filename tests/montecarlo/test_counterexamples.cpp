// Issue 17: the counterexample corpus. Every case in tests/counterexamples/*.json (schema
// "quadsim.counterexample/1", written by tools/add_counterexample.py) is flown again from its explicit
// initial state with its own config, and must still end with its status, still fail every claim it
// lists and keep its assumptions status: a change that "fixes" a case by accident, or a detector that
// stops detecting, fails here. The negative control moves a case to a benign start (hover at the
// origin, level, at rest), where the same predicate must report the claims as no longer violated.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/io/json_reader.hpp"
#include "quadsim/montecarlo/fly_state.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

std::vector<std::filesystem::path> case_files() {
  std::vector<std::filesystem::path> out;
  for (const auto& e : std::filesystem::directory_iterator(std::string(QUADSIM_SOURCE_DIR) + "/tests/counterexamples"))
    if (e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

Eigen::Vector3d vec3(const json& v) { return {v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>()}; }

int claim_index(const std::string& name) {
  for (int c = 0; c < verify::kClaimCount; ++c)
    if (name == verify::kClaimNames[c]) return c;
  return -1;
}

/// Flies a case from its explicit initial state (taken as written, not renormalised: bit-exact with the
/// flight it was recorded from) with its config.
montecarlo::RunRecord fly_case(const json& c) {
  json doc = c.at("config");
  doc.erase("initial_state");
  const io::Config config = io::parse_config(doc, c.at("id").get<std::string>());
  auto model = io::checked_model(config);
  verify::CheckedSimulator s(model);
  const json& x = c.at("initial_state");
  sim::InitialStateConfig x0;
  x0.position_W = vec3(x.at("position"));
  x0.velocity_W = vec3(x.at("velocity"));
  x0.body_rate_B = vec3(x.at("body_rate"));
  const json& q = x.at("attitude").at("quaternion");
  x0.attitude_WB = math::quat(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(), q.at(3).get<double>());
  return montecarlo::fly_state(s, x0);
}

/// Whether the flight `r` still shows the case: its status, every listed claim failing, the same
/// assumptions status. `why` says what differs.
bool still_violates(const json& c, const montecarlo::RunRecord& r, std::string& why) {
  why.clear();
  if (r.status != c.at("status").get<std::string>()) why += "status " + r.status + "; ";
  for (const json& v : c.at("violations")) {
    const int k = claim_index(v.at("claim").get<std::string>());
    if (k < 0) why += "unknown claim " + v.at("claim").get<std::string>() + "; ";
    else if (r.claim[k] != verify::Outcome::Fails) why += v.at("claim").get<std::string>() + " " + verify::to_string(r.claim[k]) + "; ";
  }
  if (verify::assumptions_name(r.assumptions) != c.at("assumptions").get<std::string>())
    why += std::string("assumptions ") + verify::assumptions_name(r.assumptions) + "; ";
  return why.empty();
}

}  // namespace

TEST_CASE("Every counterexample in tests/counterexamples still violates its claims", "[montecarlo][counterexamples]") {
  const auto files = case_files();
  REQUIRE(files.size() >= 2);  // the corpus is seeded (default run 9874, wide-rates run 723)
  for (const auto& f : files) {
    const json c = json::parse(io::read_text_file(f.string()));
    INFO(f.filename().string() << ": " << c.at("source").at("text").get<std::string>());
    REQUIRE(c.at("schema") == "quadsim.counterexample/1");
    CHECK(c.at("id").get<std::string>() + ".json" == f.filename().string());
    REQUIRE(c.at("status") == "ok");
    REQUIRE_FALSE(c.at("violations").empty());
    const montecarlo::RunRecord r = fly_case(c);
    std::string why;
    CHECK(still_violates(c, r, why));
    INFO(why);
    // The recorded values are reproduced (same config, same start): a drift is a change worth seeing.
    for (const json& v : c.at("violations")) {
      const std::string name = v.at("claim");
      const double value = name == "ud_bounded_away_from_zero" ? r.min_ud_norm
                           : name == "qtilde0_bounded_away_from_zero" ? r.min_qtilde0 : std::nan("");
      if (std::isfinite(value)) CHECK(value == Approx(v.at("value").get<double>()).epsilon(1e-6));
    }
  }
}

TEST_CASE("Counterexample replay: a case moved to a benign start is reported as not violated", "[montecarlo][counterexamples]") {
  const auto files = case_files();
  REQUIRE_FALSE(files.empty());
  json c = json::parse(io::read_text_file(files.front().string()));
  std::string why;
  REQUIRE(still_violates(c, fly_case(c), why));  // the case itself violates (so the control below is one)
  c["initial_state"] = {{"position", {0, 0, 0}}, {"velocity", {0, 0, 0}}, {"body_rate", {0, 0, 0}},
                        {"attitude", {{"quaternion", {1, 0, 0, 0}}}}};
  CHECK_FALSE(still_violates(c, fly_case(c), why));
  for (const json& v : c.at("violations")) CHECK_THAT(why, Catch::Contains(v.at("claim").get<std::string>() + " holds"));
}

TEST_CASE("The inside-the-assumptions case is a sampled-data violation: at 800 Hz the same start holds",
          "[montecarlo][counterexamples]") {
  // tests/counterexamples/sampled_data_inside_ud_seed1.json: ω̃(0) = 2e-16, its DT path stays 1e-4 above
  // δ = 0.0999, so in continuous time V ≡ 0 and ‖u_d‖ = ‖ẍ_d + g e_z‖ ≥ δ. Under the 400 Hz hold e_2
  // grows from 0 and ‖u_d‖ dips 4.5e-4 below δ. Halving the period must remove the violation, with the
  // start still inside: the cause is the hold, not the start or the detector.
  json c = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) +
                                          "/tests/counterexamples/sampled_data_inside_ud_seed1.json"));
  REQUIRE(c.at("config").at("controller").at("rate_hz") == 400.0);
  const montecarlo::RunRecord at400 = fly_case(c);
  REQUIRE(at400.assumptions == verify::Tristate::True);
  REQUIRE(at400.claim[verify::kUdBounded] == verify::Outcome::Fails);
  c["config"]["controller"]["rate_hz"] = 800.0;
  const montecarlo::RunRecord at800 = fly_case(c);
  CHECK(at800.status == "ok");
  CHECK(at800.assumptions == verify::Tristate::True);
  CHECK(at800.claim[verify::kUdBounded] == verify::Outcome::Holds);
  CHECK(at800.min_ud_norm > 0.0999);
  CHECK(at400.min_ud_norm < 0.0999);
}
