// The generic claims (verify/generic_claims.hpp), judged against the reference itself for every controller,
// and the claim-set registry (verify/claim_sets.hpp): each controller's flights carry its own set's
// verdicts in the generic form, and the generic claims beside them.
//
// The metric and verdict cases are hand computations on synthetic samples. The negative controls are
// healthy flights (status ok) that violate exactly one generic claim where the rule judges it; each
// REQUIREs status ok and no stop reason, so that it reaches the comparison it names.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/math/quaternion.hpp"
#include "quadsim/verify/claim_sets.hpp"
#include "quadsim/verify/generic_claims.hpp"

using namespace quadsim;
using Eigen::Vector3d;
using verify::Outcome;

namespace {

model::StateVector at(const Vector3d& x, const Vector3d& v) {
  return model::make_state(x, v, math::Quat::Identity(), Vector3d::Zero());
}

io::Config lee_config(double k_x_scale) {
  io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/lee.json");
  c.controller.lee.actuator = control::Actuator::Ideal;
  c.controller.lee.k_x *= k_x_scale;
  c.simulation.duration = 10.0;
  return c;
}

}  // namespace

SCENARIO("generic claims: tracking errors after the settling time, by hand", "[verify][generic_claims]") {
  const control::Reference hover(control::HoverReference{Vector3d(0, 0, 1)});
  verify::GenericClaimsSetup setup{hover, verify::RecoveryCriteria{}, verify::TrackingThresholds{1.0, 0.2, 0.3}, 0.0, 0.5};
  verify::FlightMetricsObserver obs(hover, setup.recovery, 0.0, 0.5);
  obs.set_tracking(setup.tracking.settling_time);
  control::ControlOutput out;
  control::Diagnostics d;
  // Before the settling time a 5 m error is not counted; after it, errors 0.1 / 0.15 m and 0.2 / 0 m/s.
  obs.observe(0.5, at(Vector3d(5, 0, 1), Vector3d::Zero()), out, d, true);
  obs.observe(1.0, at(Vector3d(0.1, 0, 1), Vector3d(0, 0.2, 0)), out, d, true);
  obs.observe(1.5, at(Vector3d(0, 0.15, 1), Vector3d::Zero()), out, d, true);
  verify::FlightMetrics m = obs.finish();
  CHECK(m.tracking_samples == 2);
  CHECK(m.max_position_error == Approx(0.15));
  CHECK(m.max_velocity_error == Approx(0.2));
  CHECK(m.rms_position_error == Approx(std::sqrt((0.01 + 0.0225) / 2)));
  CHECK(m.rms_velocity_error == Approx(std::sqrt(0.04 / 2)));
  // The last sample: 0.15 m against recovery's 0.1 m is the worst ratio, 1.5.
  CHECK(m.final_recovery_ratio == Approx(1.5));
  CHECK_FALSE(m.recovered);

  WHEN("judged for a flight that ended ok at 1.5 s") {
    const verify::ClaimsResult r = verify::judge_generic_claims(setup, m, verify::FlightEnd::Ok, 1.5);
    const verify::ClaimVerdict* t = r.find("tracking_error_bounded");
    REQUIRE(t != nullptr);
    THEN("the velocity error is the nearer to its radius (0.2/0.3 > 0.15/0.2 is false): position reported") {
      // 0.15 / 0.2 = 0.75 > 0.2 / 0.3 = 0.667: the position error is the one nearest to failing.
      CHECK(std::string(t->quantity) == "max_position_error");
      CHECK(t->verdict.value == Approx(0.15));
      CHECK(t->verdict.threshold == Approx(0.2));
      CHECK(t->verdict.outcome == Outcome::Holds);
      CHECK(r.find("recovered")->verdict.outcome == Outcome::Fails);
      CHECK(std::string(r.find("recovered")->source) == "generic");
      CHECK(r.find("recovered")->assumptions == verify::Tristate::True);
    }
  }
  WHEN("the radius is below the error") {
    verify::GenericClaimsSetup tight = setup;
    tight.tracking.position = 0.1;
    const verify::ClaimsResult r = verify::judge_generic_claims(tight, m, verify::FlightEnd::Ok, 1.5);
    THEN("tracking fails with no stop reason") {
      CHECK(r.find("tracking_error_bounded")->verdict.outcome == Outcome::Fails);
      CHECK(std::string(r.find("tracking_error_bounded")->verdict.reason).empty());
    }
  }
  WHEN("the flight ended before the settling time, diverged, or failed in the solver") {
    const verify::FlightMetrics none = verify::FlightMetricsObserver(hover, setup.recovery, 0.0, 0.5).finish();
    const auto early = verify::judge_generic_claims(setup, none, verify::FlightEnd::Ok, 0.5);
    const auto div = verify::judge_generic_claims(setup, m, verify::FlightEnd::Diverged, 1.5);
    const auto sol = verify::judge_generic_claims(setup, m, verify::FlightEnd::SolverFailure, 1.5);
    THEN("not judged, fails, not judged") {
      CHECK(early.find("tracking_error_bounded")->verdict.outcome == Outcome::NotJudged);
      CHECK(div.find("tracking_error_bounded")->verdict.outcome == Outcome::Fails);
      CHECK(div.find("recovered")->verdict.outcome == Outcome::Fails);
      CHECK(sol.find("tracking_error_bounded")->verdict.outcome == Outcome::NotJudged);
      CHECK(sol.find("recovered")->verdict.outcome == Outcome::NotJudged);
    }
  }
}

SCENARIO("generic claims: every controller's flight carries them, and its own set's verdicts", "[verify][generic_claims]") {
  GIVEN("the PX4 comparison config from a 0.2 m offset") {
    io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/px4.json");
    c.initial_state.position_W = Vector3d(0.2, 0, 0);
    const verify::CheckedFlight f = test::fly_checked(c);
    THEN("PX4 has no set of its own and holds both generic claims") {
      REQUIRE(f.status == sim::FlightStatus::Ok);
      CHECK(std::string(f.claims.set) == "generic");
      CHECK(f.claims.claim_count == 0);
      CHECK(f.generic.claim_count == verify::kGenericClaimCount);
      CHECK(f.generic.find("recovered")->verdict.outcome == Outcome::Holds);
      CHECK(f.generic.find("tracking_error_bounded")->verdict.outcome == Outcome::Holds);
      CHECK(test::checked_model(c)->claim_names() ==
            std::vector<std::string>{"recovered", "tracking_error_bounded"});
    }
  }
  GIVEN("the default Kang study's config from 30 degrees") {
    io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
    const verify::CheckedFlight f = test::fly_checked(c);
    THEN("the Kang set's verdicts are the monitor's, in its order, with their sources") {
      REQUIRE(f.monitor.has_value());
      REQUIRE(f.claims.claim_count == verify::kClaimCount);
      CHECK(std::string(f.claims.set) == "kang");
      for (int i = 0; i < verify::kClaimCount; ++i) {
        CHECK(std::string(f.claims.claims[i].name) == verify::kClaimNames[i]);
        CHECK(f.claims.claims[i].verdict.outcome == f.monitor->claims[i].outcome);
        CHECK(f.claims.claims[i].assumptions == f.monitor->assumptions);
        CHECK(std::string(f.claims.claims[i].source) == (verify::kTheorem2Claim[i] ? "Thm 2" : "proof"));
      }
      CHECK(f.generic.find("recovered")->verdict.outcome == Outcome::Holds);
    }
  }
}

SCENARIO("generic claims: negative controls on healthy Lee flights", "[verify][generic_claims][negative]") {
  GIVEN("Lee with no position gain (k_x = 0) from a 0.3 m offset: it holds still, 0.3 m away") {
    io::Config c = lee_config(0.0);
    c.initial_state.position_W = Vector3d(0.3, 0, 0);
    const verify::CheckedFlight f = test::fly_checked(c);
    THEN("a healthy flight that tracks within 0.5 m but never recovers to 0.1 m: recovered fails") {
      REQUIRE(f.status == sim::FlightStatus::Ok);
      const verify::ClaimVerdict* rec = f.generic.find("recovered");
      CHECK(std::string(rec->verdict.reason).empty());
      CHECK(rec->verdict.value > 1.0);
      CHECK(rec->verdict.outcome == Outcome::Fails);
      CHECK(f.generic.find("tracking_error_bounded")->verdict.outcome == Outcome::Holds);
    }
  }
  GIVEN("the same start with the tracking radius 0.2 m") {
    io::Config c = lee_config(0.0);
    c.initial_state.position_W = Vector3d(0.3, 0, 0);
    c.checks.tracking.position = 0.2;
    c.checks.tracking_given = true;
    const verify::CheckedFlight f = test::fly_checked(c);
    THEN("tracking_error_bounded fails on an ok flight, judged on its samples after the settling time") {
      REQUIRE(f.status == sim::FlightStatus::Ok);
      const verify::ClaimVerdict* t = f.generic.find("tracking_error_bounded");
      CHECK(std::string(t->verdict.reason).empty());
      CHECK(std::string(t->quantity) == "max_position_error");
      CHECK(t->verdict.value == Approx(0.3).margin(0.01));
      CHECK(t->verdict.outcome == Outcome::Fails);
      CHECK(f.metrics.tracking_samples > 0);
    }
  }
}

SCENARIO("a controller failure says what stopped the flight", "[verify][sim][controller_failure]") {
  GIVEN("Lee with k_x = 4 started 1 m along x and m g / 4 above the reference, at rest, level") {
    io::Config c = lee_config(1.0);
    c.controller.lee.k_x = 4.0;
    c.controller.lee.k_v = 1.0;
    // A = −k_x e_x + m g e_z = (−4, 0, −m g + m g) = (−4, 0, 0) exactly: b3_d ∥ b1c(ψ = 0) = e_x.
    const double e_z = c.vehicle.mass * c.vehicle.gravity / 4.0;
    c.initial_state.position_W = Vector3d(1.0, 0, e_z);
    const verify::CheckedFlight f = test::fly_checked(c);
    THEN("the flight ends controller_failure with the heading guard's reason, not ‖u_d‖'s") {
      REQUIRE(f.status == sim::FlightStatus::ControllerFailure);
      CHECK(f.message.find("desired heading undefined") != std::string::npos);
      CHECK(f.message.find("|u_d|") == std::string::npos);
      CHECK(f.final_diagnostics.failure == control::ControllerFailure::HeadingUndefined);
    }
  }
}

SCENARIO("recovery's tilt bound is decided as acos decides it, also within 1e-9 of the bound's cosine", "[verify][metrics]") {
  const control::Reference hover(control::HoverReference{Vector3d::Zero()});
  const verify::RecoveryCriteria crit;  // 5 degrees
  const auto recovered_at = [&](double tilt_deg) {
    verify::FlightMetricsObserver obs(hover, crit, 0.0, 0.01);
    control::ControlOutput out;
    control::Diagnostics d;
    const model::StateVector x = model::make_state(Vector3d::Zero(), Vector3d::Zero(),
                                                   math::q_axis(Vector3d::UnitX(), tilt_deg * math::kPi / 180.0),
                                                   Vector3d::Zero());
    obs.observe(0.0, x, out, d, true);
    const verify::FlightMetrics m = obs.finish();
    // The independent decision: the tilt angle itself against the bound.
    const bool by_acos = math::tilt_angle(model::attitude_WB(x)) * 180.0 / math::kPi <= crit.tilt_deg;
    CHECK(m.recovered == by_acos);
    CHECK(m.final_recovery_ratio == Approx(tilt_deg / crit.tilt_deg));
    return m.recovered;
  };
  CHECK(recovered_at(4.0));
  CHECK_FALSE(recovered_at(6.0));
  // 1e-7 degrees from the bound: cosines 1.5e-10 apart, inside the ±1e-9 band where acos decides (the
  // branch this case is for: asserted, not assumed).
  const double cos_bound = std::cos(crit.tilt_deg * math::kPi / 180.0);
  for (const double tilt : {5.0 - 1e-7, 5.0 + 1e-7})
    CHECK(std::abs(std::cos(tilt * math::kPi / 180.0) - cos_bound) < 1e-9);
  CHECK(recovered_at(5.0 - 1e-7));
  CHECK_FALSE(recovered_at(5.0 + 1e-7));
}
