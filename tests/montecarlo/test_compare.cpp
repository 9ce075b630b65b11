// montecarlo/compare: the comparison study's Lee claim (Prop. 1 almost-global attractiveness) with
// its three-valued verdict, a positive control (ideal actuator: inside, recovers) and a negative
// control that reaches the detector (healthy, status-ok flights inside the assumptions held to a
// recovery bound no flight can meet: the claim must fail, not the classification).
#include <catch2/catch.hpp>

#include "quadsim/io/config.hpp"
#include "quadsim/montecarlo/compare.hpp"
#include "quadsim/verify/checked_flight.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

/// configs/compare/lee.json with 4 s RK4 flights, small starts (tilt ≤ 30°, slow rates), an actuator.
montecarlo::CompareEntry lee_entry(const std::string& actuator) {
  json doc = io::load_config_document(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/lee.json");
  doc["simulation"]["duration"] = 4.0;
  doc["simulation"]["integrator"] = {{"type", "rk4"}, {"substeps", 1}};
  doc["controller"]["actuator"] = actuator;
  montecarlo::CompareEntry e;
  e.name = "lee_" + actuator;
  const io::Config cfg = io::parse_config(doc, e.name);
  e.model = std::make_shared<const sim::FlightModel>(cfg);
  e.resolved = io::to_json(cfg);
  return e;
}

montecarlo::CompareSettings small_starts() {
  montecarlo::CompareSettings s;
  s.sampling.n = 8;
  s.sampling.seed = 3;
  s.sampling.sampler.attitude = montecarlo::AttitudeDistribution::TiltLimited;
  s.sampling.sampler.max_tilt_deg = 30;
  s.sampling.sampler.position_min = Eigen::Vector3d::Constant(-0.2);
  s.sampling.sampler.position_max = Eigen::Vector3d::Constant(0.2);
  s.sampling.sampler.velocity_radius = 0.1;
  s.sampling.sampler.body_rate_radius = 0.1;
  return s;
}

}  // namespace

SCENARIO("the Lee claim is judged inside its own assumptions", "[compare][lee]") {
  GIVEN("small starts under Lee with the ideal actuator the theory assumes") {
    const std::vector<montecarlo::CompareEntry> entries = {lee_entry("ideal")};
    montecarlo::CompareSettings s = small_starts();
    WHEN("the recovery bounds are the study's") {
      const auto res = montecarlo::run_compare(entries, s, 2, false, nullptr);
      const json rep = montecarlo::compare_report(entries, s, res);
      const json& c = rep["configurations"][0]["lee_claims"];
      THEN("every run is inside Prop. 1 (Ψ(0) < 2 and the rate bound) and the claim holds") {
        CHECK(c["inside"] == 8);
        CHECK(c["holds_inside"] == 8);
        CHECK(c["status_inside"] == "holds");
        for (const auto& psi : rep["configurations"][0]["lee_runs"]["psi0"]) CHECK(psi.get<double>() < 2.0);
      }
    }
    WHEN("the recovery bound is one no flight can meet (negative control)") {
      s.criteria.position = 1e-12;
      const auto res = montecarlo::run_compare(entries, s, 2, false, nullptr);
      const json rep = montecarlo::compare_report(entries, s, res);
      const json& e = rep["configurations"][0];
      THEN("the flights are healthy and inside, and the detector fails the claim for each") {
        CHECK(e["status"]["ok"] == 8);  // status ok: the claim fails, not the flight
        CHECK(e["lee_claims"]["inside"] == 8);
        CHECK(e["lee_claims"]["fails_inside"] == 8);
        CHECK(e["lee_claims"]["status_inside"] == "fails");
      }
    }
  }
  GIVEN("the same starts with the saturated actuator") {
    const std::vector<montecarlo::CompareEntry> entries = {lee_entry("saturated")};
    const montecarlo::CompareSettings s = small_starts();
    const auto res = montecarlo::run_compare(entries, s, 1, false, nullptr);
    const json rep = montecarlo::compare_report(entries, s, res);
    THEN("every run is outside (the theory assumes unbounded thrust), so nothing inside is judged") {
      const json& c = rep["configurations"][0]["lee_claims"];
      CHECK(c["inside"] == 0);
      CHECK(c["outside"] == 8);
      CHECK(c["status_inside"] == "inconclusive");
    }
  }
}

SCENARIO("the Lee claims monitor is flown beside the metrics and tallied per proposition", "[compare][lee]") {
  GIVEN("small starts under Lee with the ideal actuator, the entry carrying the monitor's set-up") {
    montecarlo::CompareEntry e = lee_entry("ideal");
    io::Config cfg = io::parse_config(e.resolved, e.name);
    e.lee_monitor = verify::make_lee_monitor_setup(cfg, cfg.checks);
    REQUIRE(e.lee_monitor);
    const std::vector<montecarlo::CompareEntry> entries = {e};
    const montecarlo::CompareSettings s = small_starts();
    const auto one = montecarlo::run_compare(entries, s, 1, false, nullptr);
    const auto two = montecarlo::run_compare(entries, s, 2, false, nullptr);
    const json rep = montecarlo::compare_report(entries, s, two);
    const json& m = rep["configurations"][0]["lee_monitor"];
    THEN("every claim is reported per run, three-valued, with its proposition's assumptions") {
      for (const char* name : verify::kLeeClaimNames) {
        REQUIRE(m["runs"][name]["verdict"].size() == 8);
        REQUIRE(m["runs"][name]["assumptions"].size() == 8);
        const json& c = m["claims"][name];
        CHECK(c["inside"].get<int>() + c["outside"].get<int>() + c["unknown"].get<int>() == 8);
      }
      // Prop. 1 holds at these small starts and its level-set bound is kept; Props. 2 and 3 need gains the
      // paper's scaled ones do not meet (verify/lee_monitor.hpp), so every run is outside them.
      CHECK(m["claims"]["attitude_error_bounded"]["inside"] == 8);
      CHECK(m["claims"]["attitude_error_bounded"]["status_inside"] == "holds");
      CHECK(m["claims"]["converged"]["outside"] == 8);
      CHECK(m["claims"]["exponential_decay"]["status_inside"] == "inconclusive");
    }
    THEN("the per-run verdicts do not depend on the threads") {
      for (std::size_t i = 0; i < 8; ++i)
        for (int k = 0; k < verify::kLeeClaimCount; ++k) {
          CHECK(one.records[0][i].lee_outcome[k] == two.records[0][i].lee_outcome[k]);
          CHECK(one.records[0][i].lee_assumptions[k] == two.records[0][i].lee_assumptions[k]);
        }
      CHECK(montecarlo::compare_report(entries, s, one)["configurations"] == rep["configurations"]);
    }
  }
  GIVEN("an entry without the monitor's set-up (a Kang or PX4 configuration)") {
    const std::vector<montecarlo::CompareEntry> entries = {lee_entry("ideal")};
    const montecarlo::CompareSettings s = small_starts();
    const json rep = montecarlo::compare_report(entries, s, montecarlo::run_compare(entries, s, 1, false, nullptr));
    THEN("no lee_monitor block is written") { CHECK_FALSE(rep["configurations"][0].contains("lee_monitor")); }
  }
}
