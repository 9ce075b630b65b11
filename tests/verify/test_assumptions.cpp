// Theorem 2's (and Lee's) assumptions by name (verify/assumptions.hpp): what failed for a flight, the
// phrase of the run table, and what the configuration alone rules out before flying.
#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/io/run_summary.hpp"
#include "quadsim/verify/assumptions.hpp"

using namespace quadsim;
using Names = std::vector<std::string>;

namespace {
io::Config shipped(const std::string& name) { return io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/" + name); }
}  // namespace

SCENARIO("The failed Theorem 2 assumptions of a flight are named", "[verify][assumptions]") {
  GIVEN("the 30 degree recovery, inside every assumption") {
    const io::Config c = shipped("tilt30_recovery.json");
    const verify::CheckedFlight f = test::fly_checked(c);
    REQUIRE(f.monitor);
    REQUIRE(f.monitor->assumptions_hold());
    THEN("nothing is named, and the table's summary is left as it is") {
      CHECK(verify::theorem2_assumption_names(*f.monitor).empty());
      CHECK(verify::assumptions_reason(*f.monitor).empty());
      const nlohmann::json s = io::flight_summary(f, *test::checked_model(c), c);
      CHECK(verify::with_assumptions_reason(s, *f.monitor) == s);
      CHECK(verify::config_failed_assumptions(*test::checked_model(c)->monitor_setup()).empty());
    }
  }
  GIVEN("the same start with the saturated actuator") {
    io::Config c = shipped("tilt30_recovery.json");
    c.controller.kang.actuator = control::Actuator::Saturated;
    const auto model = test::checked_model(c);
    verify::CheckedSimulator sim(model);
    const verify::CheckedFlight f = sim.fly(c.initial_state);
    REQUIRE(f.monitor);
    REQUIRE(f.monitor->assumptions == verify::Tristate::False);
    THEN("ideal_actuator is the failed one, as summary.json's theorem2_assumptions.failed lists it") {
      const verify::AssumptionNames n = verify::theorem2_assumption_names(*f.monitor);
      CHECK(n.failed == Names{"ideal_actuator"});
      CHECK(n.unknown.empty());
      CHECK(verify::assumptions_reason(*f.monitor) == "failed: ideal_actuator");
      const nlohmann::json s = io::flight_summary(f, *model, c);
      const nlohmann::json& a = s["claims"]["theorem2_assumptions"];
      CHECK(a["failed"] == nlohmann::json(n.failed));
      CHECK_FALSE(a.contains("reason"));  // summary.json unchanged: the phrase is the table's
      const nlohmann::json t = verify::with_assumptions_reason(s, *f.monitor);
      CHECK(t["claims"]["theorem2_assumptions"]["reason"] == "failed: ideal_actuator");
      AND_THEN("the configuration alone says no run can be inside") {
        CHECK(verify::config_failed_assumptions(*model->monitor_setup()) == Names{"ideal_actuator"});
      }
    }
  }
  GIVEN("the implementation gains (the gain condition fails) without DT shaping") {
    io::Config c = shipped("impl_gains_tilt30.json");
    c.dt_shaping.enabled = false;
    const auto model = test::checked_model(c);
    verify::CheckedSimulator sim(model);
    const verify::CheckedFlight f = sim.fly(c.initial_state);
    REQUIRE(f.monitor);
    THEN("both are named in report order, and the omega bound is unknown (nothing certified)") {
      const verify::AssumptionNames n = verify::theorem2_assumption_names(*f.monitor);
      CHECK(n.failed == Names{"dt_shaping", "gain_condition"});
      CHECK(n.unknown == Names{"omega_tilde0_within_bound"});
      const std::string why = verify::assumptions_reason(*f.monitor);
      CHECK(why.rfind("failed: dt_shaping, gain_condition; unknown: omega_tilde0_within_bound (", 0) == 0);
      CHECK(verify::config_failed_assumptions(*model->monitor_setup()) == Names{"dt_shaping", "gain_condition"});
    }
  }
}

SCENARIO("The failed conditions of Lee's propositions are named per claim", "[verify][assumptions]") {
  io::Config c = shipped("compare/lee.json");  // saturated rotors: outside every proposition
  c.simulation.duration = 1.0;
  c.initial_state.attitude_WB = math::q_axis(Eigen::Vector3d::UnitX(), 10.0 * math::kPi / 180.0);
  const auto model = test::checked_model(c);
  verify::CheckedSimulator sim(model);
  const verify::CheckedFlight f = sim.fly(c.initial_state);
  REQUIRE(f.lee);
  const verify::LeeClaimsResult& l = *f.lee;
  REQUIRE(l.conditions.prop1);         // the start is inside Prop. 1 ...
  REQUIRE_FALSE(l.conditions.prop2);   // ... not inside Prop. 2 (the paper's gains: lee_conditions.hpp)
  CHECK(verify::lee_assumption_names(l, verify::kLeeAttitudeBounded).failed == Names{"ideal_actuator"});
  CHECK(verify::lee_assumption_names(l, verify::kLeePositionBounded).failed == Names{"ideal_actuator", "prop2"});
  CHECK(verify::lee_assumption_names(l, verify::kLeeExponentialDecay).failed == Names{"ideal_actuator", "prop2"});
  CHECK(verify::lee_assumption_names(l, verify::kLeeConverged).failed == Names{"ideal_actuator", "prop2_gains"});
  for (int i = 0; i < verify::kLeeClaimCount; ++i)  // named exactly when the claim is outside
    CHECK(verify::lee_assumption_names(l, i).failed.empty() == (l.assumptions[i] == verify::Tristate::True));
  CHECK(verify::config_failed_assumptions(*model->lee_monitor_setup()) == Names{"ideal_actuator"});
  verify::LeeClaimsResult none;
  CHECK(verify::lee_assumption_names(none, verify::kLeeConverged).unknown == Names{"no_controller_sample"});
}
