// Issue 4: per-flight verdicts detect what they must, and `certify` refuses or flags bad gains.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <fstream>
#include <random>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {
io::Config shipped(const std::string& name) { return io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/" + name); }
verify::CheckedFlight fly(const io::Config& c) {
  verify::CheckedSimulator s(test::checked_model(c));
  return s.fly(c.initial_state);
}
}  // namespace

SCENARIO("A 30 degree recovery holds every judged claim inside the assumptions", "[verify][claims]") {
  const verify::CheckedFlight r = fly(shipped("tilt30_recovery.json"));
  REQUIRE(r.monitor);
  const auto& m = *r.monitor;
  CHECK(m.assumptions_hold());
  CHECK(m.ud_bounded_away_from_zero().holds());
  CHECK(m.qtilde0_bounded_away_from_zero().holds());
  CHECK(m.converged().holds());
  // A DT start from rest keeps V at round-off (V(0) ~ 1e-32, never above the floor): there is nothing to
  // decay, so the decay claim (and V's monotonicity) are not judged rather than vacuously holding.
  CHECK(m.V_peak <= 1e-6);  // checks.lyapunov_floor (default)
  CHECK(m.exponential_decay().outcome == verify::Outcome::NotJudged);
  CHECK(std::string(m.exponential_decay().reason).find("lyapunov_floor") != std::string::npos);
  CHECK(m.lyapunov_nonincreasing().outcome == verify::Outcome::NotJudged);
  CHECK_FALSE(m.all_claims_hold());
  CHECK_FALSE(m.any_theorem2_claim_fails());
  CHECK(m.min_ud_norm > 9.0);  // a 30 degree DT blend keeps u_d near g
  CHECK(m.min_qtilde0 > 0.99);
}

SCENARIO("An exactly inverted start without DT shaping fails qtilde0_bounded_away_from_zero", "[verify][claims]") {
  io::Config c = shipped("tilt170_no_dt.json");
  c.initial_state.attitude_WB = math::q_axis(Eigen::Vector3d::UnitX(), math::kPi);  // exactly inverted
  const verify::CheckedFlight r = fly(c);
  REQUIRE(r.monitor);
  CHECK(r.monitor->qtilde0_bounded_away_from_zero().fails());
  CHECK(r.monitor->min_qtilde0 < 0.05);
  CHECK_FALSE(r.monitor->assumptions_hold());  // DT off: outside the theorem, reported as such
  CHECK_FALSE(r.monitor->assume_dt);
}

SCENARIO("Implementation gains fail Theorem 2's gain condition", "[verify][claims]") {
  const auto model = test::checked_model(shipped("impl_gains_tilt30.json"));
  const auto& cert = model->monitor_setup()->certificate;
  CHECK_FALSE(cert.gain_condition);
  CHECK(cert.gain_ratio == Approx(0.097).margin(0.001));
  // and the CLI says so with exit code 3
  const std::string cmd = std::string(QUADSIM_BINARY) + " certify " + QUADSIM_SOURCE_DIR +
                          "/configs/impl_gains_tilt30.json > /dev/null 2>&1";
  CHECK(WEXITSTATUS(std::system(cmd.c_str())) == 3);
  const std::string ok = std::string(QUADSIM_BINARY) + " certify " + QUADSIM_SOURCE_DIR +
                         "/configs/tilt30_recovery.json > /dev/null 2>&1";
  CHECK(WEXITSTATUS(std::system(ok.c_str())) == 0);
}

SCENARIO("attitude_mode paper from a random attitude fails (SPEC 5)", "[verify][claims]") {
  io::Config c = shipped("tilt30_recovery.json");
  c.controller.kang.attitude_mode = control::AttitudeMode::Paper;
  std::mt19937_64 g(3);
  std::normal_distribution<double> N;
  Eigen::Vector4d v(N(g), N(g), N(g), N(g));
  v.normalize();
  c.initial_state.attitude_WB = math::quat(v[0], v[1], v[2], v[3]);
  c.initial_state.body_rate_B = Eigen::Vector3d(0.3, -0.2, 0.4);
  c.initial_state.velocity_W = Eigen::Vector3d(0.5, 0.2, -0.3);
  const verify::CheckedFlight r = fly(c);
  // Its q̃ has no yaw, so τ_z latches and the yaw rate ramps (SPEC §5): judged against the full
  // desired attitude, the flight does not converge.
  CHECK(r.status == sim::FlightStatus::Ok);
  CHECK(r.monitor->converged().fails());
  CHECK(std::abs(model::body_rate_B(r.final_state).z()) > 1.0);
  CHECK_FALSE(r.monitor->assume_law);
}

SCENARIO("Non-Hurwitz gains are refused with the field named", "[verify][claims]") {
  json doc = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json"));
  doc["vehicle"] = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) + "/configs/vehicles/paper_simulation.json"));
  doc["controller"]["K_i"] = {2, 12, 2};
  try {
    io::parse_config(doc, "t");
    FAIL("accepted non-Hurwitz K_i");
  } catch (const io::ConfigError& e) {
    CHECK(e.path() == "controller.K_i[1]");
  }
}

SCENARIO("A non-finite command is a controller failure, not a solver failure or a divergence", "[verify][claims]") {
  // Mode E is singular at n = −e_z (SPEC §5): at rest g/2 above a hover reference with DT off,
  // u_d = −g e_z exactly and q_d = p_min(n) ⊗ q_z is undefined, so the held command is NaN. CVODE
  // then stops; the flight must say that the controller failed.
  json doc = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json"));
  doc["vehicle"] = json::parse(io::read_text_file(std::string(QUADSIM_SOURCE_DIR) + "/configs/vehicles/paper_simulation.json"));
  doc["initial_state"] = {{"position", {0.0, 0.0, 9.806 / 2}}};
  doc["reference"] = {{"type", "hover"}, {"position", {0, 0, 0}}, {"dt_shaping", {{"enabled", false}}}};
  doc["controller"]["attitude_mode"] = "explicit";
  doc["simulation"]["duration"] = 0.1;
  for (const char* integrator : {"cvode", "rk4"}) {
    INFO(integrator);
    doc["simulation"]["integrator"] = {{"type", integrator}};
    const verify::CheckedFlight r = fly(io::parse_config(doc, "t"));
    CHECK(r.status == sim::FlightStatus::ControllerFailure);
    CHECK(r.message.find("non-finite command") != std::string::npos);
    REQUIRE(r.monitor);
    CHECK(r.monitor->converged().fails());
    CHECK(std::string(r.monitor->converged().reason) == "controller failed");
  }
}

SCENARIO("Rotor lag puts a Kang flight outside Theorem 2's actuator assumption", "[verify][claims]") {
  GIVEN("the 30 degree recovery, inside the assumptions with ideal rotors") {
    io::Config c = shipped("tilt30_recovery.json");
    const verify::CheckedFlight ideal = fly(c);
    REQUIRE(ideal.monitor);
    REQUIRE(ideal.monitor->assumptions_hold());
    REQUIRE(ideal.monitor->assume_actuator);
    WHEN("the same flight has first-order rotor lag (actuator still \"ideal\": no clipping)") {
      c.vehicle.rotor_dynamics.enabled = true;
      c.vehicle.rotor_dynamics.time_constant_up = c.vehicle.rotor_dynamics.time_constant_down = 0.02;
      const verify::CheckedFlight lag = fly(c);
      REQUIRE(lag.monitor);
      REQUIRE(lag.status == sim::FlightStatus::Ok);
      THEN("the theorem's applied-as-commanded wrench is not assumed, so the flight is outside") {
        CHECK_FALSE(lag.monitor->assume_actuator);
        CHECK_FALSE(lag.monitor->assumptions_hold());
        CHECK(lag.monitor->assumptions == verify::Tristate::False);
      }
    }
  }
}

SCENARIO("A vehicle whose rotors cannot lift it fails exponential_decay: V grows to the end", "[verify][claims]") {
  // max_rotor_speed 100 rad/s against a hover speed of 597 rad/s, saturated rotors: the parser refuses it
  // (thrust-to-weight <= 1), so the vehicle is set here, after parsing, to fly what the check refuses.
  io::Config c = shipped("tilt30_recovery.json");
  c.controller.kang.actuator = control::Actuator::Saturated;
  c.vehicle.max_rotor_speed = 100.0;
  REQUIRE(c.vehicle.hover_rotor_speed() > 5 * c.vehicle.max_rotor_speed);
  const verify::CheckedFlight r = fly(c);
  REQUIRE(r.status == sim::FlightStatus::Ok);
  REQUIRE(r.monitor);
  const auto& m = *r.monitor;
  INFO("fell " << -model::position_W(r.final_state).z() << " m; V0 " << m.V0 << ", V_peak " << m.V_peak << " at " << m.t_peak << " s, V_final "
               << m.V_final << ", increases " << m.increases << " of " << m.samples);
  CHECK(-model::position_W(r.final_state).z() > 400.0);  // nearly free fall: g/2 (10 s)^2 = 490 m
  CHECK(m.t_peak == Approx(r.t_end).margin(1.0 / 400));  // V's peak is at the end
  CHECK(m.increases > 3 * m.samples / 4);  // V rises on most samples (those above the floor, between flips)
  CHECK(m.exponential_decay().fails());
  CHECK(std::string(m.exponential_decay().reason).find("grows to the end") != std::string::npos);
  CHECK(m.assumptions == verify::Tristate::False);  // saturated: outside, ideal_actuator named
}

SCENARIO("A Lee flight from 120 degrees that falls for 20 s fails exponential_decay: E grows to the end",
         "[verify][claims]") {
  io::Config c = shipped("compare/lee.json");  // saturated rotors, 20 s
  c.vehicle.max_rotor_speed = 100.0;
  c.initial_state.attitude_WB = math::q_axis(Eigen::Vector3d::UnitX(), 120.0 * math::kPi / 180.0);
  const verify::CheckedFlight r = fly(c);
  REQUIRE(r.status == sim::FlightStatus::Ok);
  REQUIRE(r.lee);
  const auto& l = *r.lee;
  INFO("fell " << -model::position_W(r.final_state).z() << " m; E0 " << l.E0 << ", E_peak " << l.E_peak << " at " << l.t_E_peak << " s, E_final "
               << l.E_final);
  CHECK(-model::position_W(r.final_state).z() > 1800.0);  // g/2 (20 s)^2 = 1961 m
  CHECK(l.t_E_peak == Approx(r.t_end).margin(1.0 / 400));
  const verify::Verdict& d = l.claims[verify::kLeeExponentialDecay];
  CHECK(d.fails());
  CHECK(std::string(d.reason).find("grows to the end") != std::string::npos);
}
