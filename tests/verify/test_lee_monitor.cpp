// The Lee claims monitor (verify/lee_monitor.hpp): Propositions 1–3 judged along real flights.
//
// Positive cases fly the Lee law with the gains the monitor is set up for. The negative controls are healthy
// flights (status ok) that the monitor judges inside one claim's proposition and that violate that claim:
// the monitor is set up for the gains the propositions are evaluated for, while the vehicle flies gains
// that break the claim (weak attitude gains, no position gain, ...). Each control REQUIREs that the flight
// is ok, inside the claim's assumptions and that the claim fails, so it reaches the detector.
#include <catch2/catch.hpp>
#include <cmath>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/io/run_summary.hpp"
#include "quadsim/math/quaternion.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/verify/lee_monitor.hpp"

using namespace quadsim;
using verify::Outcome;
using verify::Tristate;

namespace {

io::Config lee_config() {
  io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/lee.json");
  c.controller.lee.actuator = control::Actuator::Ideal;
  c.simulation.duration = 10.0;
  return c;
}

/// Gains that satisfy Prop. 2's gain conditions on the default vehicle with ψ1 = 0.02, e_xmax = 0.05 m
/// (the paper's scaled gains do not: lee_conditions.hpp): k_R ×64, k_Ω ×8, k_v ×8, k_x ×4. At 400 Hz the
/// rate loop stays well inside the hold's stability (k_Ω T / J_x = 0.65).
control::LeeParams prop2_gains(const model::VehicleParams& v) {
  control::LeeParams p = control::LeeParams::scaled_from_paper(v);
  p.k_R *= 64.0;
  p.k_Omega *= 8.0;
  p.k_v *= 8.0;
  p.k_x *= 4.0;
  return p;
}

verify::LeeClaimsSetup setup_for(const io::Config& c, const control::LeeParams& gains, double psi1, double e_x_max) {
  verify::LeeClaimsSetup s;
  s.gains = gains;
  s.vehicle = c.vehicle;
  s.options.psi1 = psi1;
  s.options.e_x_max = e_x_max;
  s.ideal_actuator = true;
  return s;
}

/// Flies `flown` (its own gains) from its initial state and judges it with `setup`.
verify::LeeClaimsResult judge(const io::Config& flown, const verify::LeeClaimsSetup& setup,
                               sim::FlightStatus* status = nullptr) {
  sim::Simulator sim(std::make_shared<const sim::FlightModel>(flown));
  verify::LeeClaimsObserver obs(setup);
  const sim::FlightResult r = sim.fly(flown.initial_state, nullptr, {&obs});
  if (status) *status = r.status;
  return obs.result();
}

/// A start close to hover: position error e_x [m] along x, tilt [deg] about x, velocity [m/s], body rate [rad/s].
void start(io::Config& c, double e_x, double tilt_deg, double v_x = 0.0, double w_x = 0.0) {
  c.initial_state.position_W = Eigen::Vector3d(e_x, 0.0, 0.0);
  c.initial_state.velocity_W = Eigen::Vector3d(v_x, 0.0, 0.0);
  c.initial_state.body_rate_B = Eigen::Vector3d(w_x, 0.0, 0.0);
  c.initial_state.attitude_WB = math::q_axis(Eigen::Vector3d::UnitX(), tilt_deg * math::kPi / 180.0);
}

}  // namespace

SCENARIO("Lee monitor: a 30 degree recovery with the paper's gains", "[verify][lee_monitor]") {
  GIVEN("the comparison's Lee config with an ideal actuator, started 30 degrees about x") {
    io::Config c = lee_config();
    start(c, 0.0, 30.0);
    WHEN("it is flown as `quadsim run` flies it") {
      const auto model = test::checked_model(c);
      verify::CheckedSimulator sim(model);
      const verify::CheckedFlight f = sim.fly(c.initial_state);
      REQUIRE(f.status == sim::FlightStatus::Ok);
      REQUIRE(f.lee);
      REQUIRE_FALSE(f.monitor);  // Kang's monitor is Kang's only
      const verify::LeeClaimsResult& r = *f.lee;
      const control::LeeParams& k = c.controller.lee;
      THEN("Psi(0) is 1 - cos 30 deg and equals the law's trace form of Psi") {
        CHECK(r.initial.Psi == Approx(1.0 - std::cos(30.0 * math::kPi / 180.0)).epsilon(1e-12));
        const auto& lee = std::get<control::LeeController>(model->flight().controller());
        model::StateVector x0 = model::make_state(c.initial_state.position_W, c.initial_state.velocity_W,
                                                  c.initial_state.attitude_WB, c.initial_state.body_rate_B);
        control::LeeTerms terms;
        REQUIRE(lee.law(0.0, x0, lee.initial_state(x0, 0.0), terms));
        CHECK(r.initial.Psi == Approx(terms.Psi).epsilon(1e-12));
        CHECK(r.initial.e_Omega == Approx(terms.e_Omega_B.norm()).epsilon(1e-12));
      }
      THEN("B is m g (hover) and the attitude bound is Prop. 1's level set, which the flight respects") {
        CHECK(r.B == Approx(c.vehicle.mass * c.vehicle.gravity).epsilon(1e-12));
        const double psi_bar = r.initial.Psi + c.vehicle.inertia.maxCoeff() * r.initial.e_Omega * r.initial.e_Omega / (2.0 * k.k_R);
        CHECK(r.psi_bound == Approx(psi_bar).epsilon(1e-12));
        CHECK(r.max_psi >= r.initial.Psi);
        CHECK(r.max_psi > r.initial.Psi + 1e-3);  // the bound is exercised: Psi grows before it falls
        CHECK(r.assumptions[verify::kLeeAttitudeBounded] == Tristate::True);
        CHECK(r.claims[verify::kLeeAttitudeBounded].holds());
      }
      THEN("with the paper's gains Prop. 2's coupling fails, so Props. 2 and 3 are outside, their claims still reported") {
        CHECK_FALSE(r.conditions.coupling.holds);
        CHECK(r.assumptions[verify::kLeePositionBounded] == Tristate::False);
        CHECK(r.assumptions[verify::kLeeExponentialDecay] == Tristate::False);
        CHECK(r.assumptions[verify::kLeeConverged] == Tristate::False);
        CHECK(r.claims[verify::kLeeExponentialDecay].holds());
        CHECK(r.claims[verify::kLeeConverged].holds());
        CHECK(r.no_claim_fails_inside());
      }
      THEN("the run summary carries the four claims with their propositions and assumptions") {
        const nlohmann::json j = io::flight_summary(f, *model, c);
        REQUIRE(j.contains("lee_claims"));
        const auto& cl = j["lee_claims"]["claims"];
        for (const char* name : verify::kLeeClaimNames) REQUIRE(cl.contains(name));
        CHECK(cl["attitude_error_bounded"]["assumptions"] == "inside");
        CHECK(cl["attitude_error_bounded"]["proposition"] == "Prop. 1");
        CHECK(cl["exponential_decay"]["assumptions"] == "outside");
        CHECK(cl["converged"]["verdict"] == "holds");
        CHECK_FALSE(j.contains("claims"));  // Kang's claims block stays Kang's
      }
    }
  }
}

SCENARIO("Lee monitor: rotor lag or a saturated actuator is outside every proposition", "[verify][lee_monitor]") {
  io::Config c = lee_config();
  start(c, 0.0, 10.0);
  c.vehicle.rotor_dynamics.enabled = true;
  c.vehicle.rotor_dynamics.time_constant_up = c.vehicle.rotor_dynamics.time_constant_down = 0.02;
  const verify::CheckedFlight lag = test::fly_checked(c);
  REQUIRE(lag.lee);
  CHECK_FALSE(lag.lee->ideal_actuator);
  CHECK(lag.lee->conditions.prop1);  // the start itself is inside Prop. 1 ...
  CHECK(lag.lee->assumptions[verify::kLeeAttitudeBounded] == Tristate::False);  // ... the actuator is not
  c.vehicle.rotor_dynamics = {};
  c.controller.lee.actuator = control::Actuator::Saturated;
  const verify::CheckedFlight sat = test::fly_checked(c);
  REQUIRE(sat.lee);
  CHECK(sat.lee->assumptions[verify::kLeeAttitudeBounded] == Tristate::False);
}

SCENARIO("Lee monitor: gains that satisfy Prop. 2 and a start inside it hold every claim", "[verify][lee_monitor]") {
  io::Config c = lee_config();
  c.controller.lee = prop2_gains(c.vehicle);
  // At the hover point, tilted 0.1 degrees: the level condition admits little with k_R this large (3 mm
  // of e_x already tilts R_d(0) by 1.1 degrees, and k_R Psi(0) alone is then 14x the bound).
  start(c, 0.0, 0.1);
  const verify::LeeClaimsSetup s = setup_for(c, c.controller.lee, 0.02, 0.05);
  sim::FlightStatus status{};
  const verify::LeeClaimsResult r = judge(c, s, &status);
  REQUIRE(status == sim::FlightStatus::Ok);
  INFO("level " << r.conditions.level.value << " < " << r.conditions.level.bound << "; e_x " << r.initial.e_x << " e_v "
                << r.initial.e_v << " Psi " << r.initial.Psi << " e_Omega " << r.initial.e_Omega);
  REQUIRE(r.conditions.prop2_gains);
  REQUIRE(r.conditions.level.holds);
  for (int i = 0; i < verify::kLeeClaimCount; ++i) {
    INFO(verify::kLeeClaimNames[i] << ": " << r.claims[i].value << " vs " << r.claims[i].threshold << " " << r.claims[i].reason);
    CHECK(r.assumptions[i] == Tristate::True);
    CHECK(r.claims[i].holds());
  }
  CHECK(r.max_e_x < 0.05);
  CHECK(r.fit.rate > 1.0);  // E decays at about twice the slow translational pole k_x/k_v
}

SCENARIO("Lee monitor negative control: weak attitude gains break Prop. 1's level bound", "[verify][lee_monitor]") {
  GIVEN("a level start spinning at 2 rad/s, judged for the paper's gains (inside Prop. 1)") {
    io::Config flown = lee_config();
    start(flown, 0.0, 0.0, 0.0, 2.0);
    const verify::LeeClaimsSetup s = setup_for(flown, flown.controller.lee, 0.5, 1.0);
    WHEN("the vehicle flies k_R / 25 and k_Omega / 50 (lightly damped)") {
      flown.controller.lee.k_R /= 25.0;
      flown.controller.lee.k_Omega /= 50.0;
      sim::FlightStatus status{};
      const verify::LeeClaimsResult r = judge(flown, s, &status);
      THEN("the flight is healthy and inside, and attitude_error_bounded fails") {
        REQUIRE(status == sim::FlightStatus::Ok);
        REQUIRE(r.assumptions[verify::kLeeAttitudeBounded] == Tristate::True);
        CHECK(r.claims[verify::kLeeAttitudeBounded].fails());
        CHECK(r.max_psi > 2.0 * r.psi_bound);
      }
    }
  }
}

SCENARIO("Lee monitor negative control: no position feedback breaks the bound on e_x", "[verify][lee_monitor]") {
  GIVEN("a start inside Prop. 2 for its gains (3 mm, 0.1 deg, drifting at 3 cm/s)") {
    io::Config flown = lee_config();
    flown.controller.lee = prop2_gains(flown.vehicle);
    start(flown, 0.003, 0.1, 0.03);
    const verify::LeeClaimsSetup s = setup_for(flown, flown.controller.lee, 0.02, 0.05);
    WHEN("the vehicle flies k_x = k_v = 0 (attitude gains kept)") {
      flown.controller.lee.k_x = 0.0;
      flown.controller.lee.k_v = 0.0;
      sim::FlightStatus status{};
      const verify::LeeClaimsResult r = judge(flown, s, &status);
      THEN("the flight is healthy and inside, and position_error_bounded fails") {
        REQUIRE(status == sim::FlightStatus::Ok);
        REQUIRE(r.assumptions[verify::kLeePositionBounded] == Tristate::True);
        CHECK(r.claims[verify::kLeePositionBounded].fails());
        CHECK(r.max_e_x > 0.2);  // 3 cm/s for 10 s
      }
    }
  }
}

SCENARIO("Lee monitor negative control: no position gain stops the exponential decay", "[verify][lee_monitor]") {
  GIVEN("a start inside Prop. 2 (3 mm off, 0.1 deg, at rest)") {
    io::Config flown = lee_config();
    flown.controller.lee = prop2_gains(flown.vehicle);
    start(flown, 0.003, 0.1);
    const verify::LeeClaimsSetup s = setup_for(flown, flown.controller.lee, 0.02, 0.05);
    WHEN("the vehicle flies k_x = 0: e_x stays at 3 mm, E at 9e-6, above the floor") {
      flown.controller.lee.k_x = 0.0;
      sim::FlightStatus status{};
      const verify::LeeClaimsResult r = judge(flown, s, &status);
      THEN("the flight is healthy and inside, the e_x bound holds, and exponential_decay fails") {
        REQUIRE(status == sim::FlightStatus::Ok);
        REQUIRE(r.assumptions[verify::kLeeExponentialDecay] == Tristate::True);
        CHECK(r.claims[verify::kLeePositionBounded].holds());
        CHECK(r.claims[verify::kLeeExponentialDecay].fails());
        CHECK(r.fit.rate < 0.05);
      }
    }
  }
}

SCENARIO("Lee monitor negative control: no position gain leaves a 0.5 m error, converged fails", "[verify][lee_monitor]") {
  GIVEN("a start 0.5 m off at level attitude, inside Prop. 3 for gains that meet Prop. 2's gain conditions") {
    io::Config flown = lee_config();
    flown.controller.lee = prop2_gains(flown.vehicle);
    start(flown, 0.5, 0.0);
    const verify::LeeClaimsSetup s = setup_for(flown, flown.controller.lee, 0.02, 0.05);
    WHEN("the vehicle flies k_x = 0") {
      flown.controller.lee.k_x = 0.0;
      sim::FlightStatus status{};
      const verify::LeeClaimsResult r = judge(flown, s, &status);
      THEN("the flight is healthy and inside Prop. 3 (outside Prop. 2: e_x(0) > e_xmax), and converged fails") {
        REQUIRE(status == sim::FlightStatus::Ok);
        REQUIRE(r.assumptions[verify::kLeeConverged] == Tristate::True);
        CHECK(r.assumptions[verify::kLeeExponentialDecay] == Tristate::False);
        CHECK(r.claims[verify::kLeeConverged].fails());
        CHECK(r.claims[verify::kLeeConverged].value == Approx(0.5).epsilon(1e-6));
      }
    }
  }
}

SCENARIO("Lee monitor: k_R = 0 bounds nothing, so the attitude claim is judged against Psi < 2", "[verify][lee_monitor]") {
  io::Config c = lee_config();
  start(c, 0.0, 0.0);  // hover: e_Omega(0) = 0 exactly, the 0/0 case of the formula
  c.controller.lee.k_R = 0.0;
  c.simulation.duration = 0.5;
  verify::LeeClaimsSetup s = setup_for(c, c.controller.lee, 0.5, 1.0);
  const verify::LeeClaimsResult r = judge(c, s);
  CHECK(std::isinf(r.psi_bound));
  CHECK(r.claims[verify::kLeeAttitudeBounded].threshold == 2.0);
  CHECK(r.initial.e_Omega == 0.0);
  CHECK(r.assumptions[verify::kLeeAttitudeBounded] == Tristate::False);  // Prop. 1's rate bound is 0, not > 0 = |e_Omega|^2
  CHECK(r.claims[verify::kLeeAttitudeBounded].judged());
}

TEST_CASE("Each claim set names what its assumptions belong to (the words of falsify's and the reports' lines)",
          "[verify][claim_sets]") {
  const std::string dir = std::string(QUADSIM_SOURCE_DIR) + "/configs/compare/";
  const struct {
    const char* file;
    const char* set;
    const char* statement;
  } cases[] = {{"lee.json", "lee", "the claim's proposition"},
               {"kang_impl.json", "kang", "Theorem 2"},
               {"px4.json", "generic", "the generic claims"}};
  for (const auto& c : cases) {
    const io::Config config = io::load_config(dir + c.file);
    const verify::CheckedModel model(config, config.checks);
    INFO(c.file);
    CHECK(std::string(model.claim_set_name()) == c.set);
    CHECK(std::string(model.statement_name()) == c.statement);
  }
}
