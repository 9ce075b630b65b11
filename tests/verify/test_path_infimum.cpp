// Theorem 2's desired-path condition inf_t ‖ẍ_d + g e_z‖ > δ is judged on the continuous path, not only
// at the controller's samples (path_infimum.hpp). Before, the monitor took the minimum at the samples:
// a falsify search found a start whose path dips to 0.0904 m/s² between samples while the samples
// showed 0.1001, so a flight outside the assumptions was counted inside (and as a counterexample).
#include <catch2/catch.hpp>
#include <cmath>

#include "../support/checked_flight.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/verify/path_infimum.hpp"

using namespace quadsim;

SCENARIO("hermite_min_norm finds a path's interior minimum exactly for a cubic path", "[verify][path]") {
  // u(t) = [m, c (t − t*), ½ p (t − t*)² + k (t − t*)³]: a cubic, so its Hermite interpolant is itself,
  // and ‖u‖² = m² + c² s² + O(s⁴) has its minimum m at s = 0, i.e. at t* inside the period.
  const double m = 0.0856, c = 48.0, p = 30.0, k = -7.0, h = 1.0 / 400, t_star = 0.37 * h;
  const auto u = [&](double t) {
    const double s = t - t_star;
    return Eigen::Vector3d(m, c * s, 0.5 * p * s * s + k * s * s * s);
  };
  const auto du = [&](double t) {
    const double s = t - t_star;
    return Eigen::Vector3d(0.0, c, p * s + 3 * k * s * s);
  };
  const double got = verify::hermite_min_norm(u(0), du(0), u(h), du(h), h);
  CHECK(got == Approx(m).epsilon(1e-12));
  CHECK(std::min(u(0).norm(), u(h).norm()) > m + 0.01);  // the endpoints alone miss the dip
  // A monotone period: the minimum is the smaller endpoint.
  const Eigen::Vector3d a(1, 2, 3), b(0.5, 1, 1.5);
  CHECK(verify::hermite_min_norm(a, b - a, b, b - a, 1.0) == Approx(b.norm()).epsilon(1e-12));
}

SCENARIO("a flight whose DT path dips below delta between samples is outside the assumptions", "[verify][path][claims]") {
  // A start at rest at a hover reference tilted by θ0: the DT path is u(t) = (1 − f) g e_z + f g b3₀ with
  // f(τ) = (τ³ − 5τ² + 2τ + 2) e^{−τ}/2, τ = a t (SPEC §3), whose minimum norm is g cos(θ0/2), at f = ½.
  // a = 2.008 puts that instant half-way between two 400 Hz samples (τ* = 0.5547, t* = 0.27627 s).
  io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
  const double theta0 = 178.0 * math::kPi / 180.0, g = c.vehicle.gravity, a = 2.008;
  c.initial_state.attitude_WB = math::q_axis(Eigen::Vector3d::UnitX(), theta0);
  c.dt_shaping.a = a;
  c.simulation.duration = 1.0;
  const double path_min = g * std::cos(theta0 / 2);  // 0.17114 m/s²
  // The path at the samples, from the closed form (independent of the controller and the monitor).
  const Eigen::Vector3d b3(0.0, -std::sin(theta0), std::cos(theta0));
  double sampled_min = 1e300;
  for (int k = 0; k <= 400; ++k) {
    const double tau = a * k / 400.0;
    const double f = (tau * tau * tau - 5 * tau * tau + 2 * tau + 2) * std::exp(-tau) / 2;
    sampled_min = std::min(sampled_min, (g * ((1 - f) * Eigen::Vector3d::UnitZ() + f * b3)).norm());
  }
  REQUIRE(sampled_min > path_min + 5e-3);  // the samples miss the dip by 0.011 m/s²

  const auto fly = [](const io::Config& cfg) {
    verify::CheckedSimulator s(test::checked_model(cfg));
    return s.fly(cfg.initial_state);
  };
  GIVEN("delta between the path's minimum and the samples' minimum") {
    c.checks.omega_bound_min_ud_norm = 0.5 * (path_min + sampled_min);
    const verify::CheckedFlight r = fly(c);
    REQUIRE(r.status == sim::FlightStatus::Ok);
    REQUIRE(r.monitor);
    THEN("the monitor's path minimum is the closed form's, and the flight is outside") {
      CHECK(r.monitor->ud_min_dt_path == Approx(path_min).epsilon(1e-7));
      CHECK(r.monitor->omega_tilde0 < 1e-12);  // ω̃(0) = 0: only the path condition can put it outside
      CHECK(r.monitor->omega_tilde0_bound == 0.0);
      CHECK(r.monitor->assume_omega == verify::Tristate::False);
      CHECK(r.monitor->assumptions == verify::Tristate::False);
    }
  }
  GIVEN("delta within the infimum's tolerance of the path's minimum, on either side") {
    for (const double offset : {+0.5 * verify::kPathInfimumTolerance, -0.5 * verify::kPathInfimumTolerance}) {
      c.checks.omega_bound_min_ud_norm = path_min + offset;
      const verify::CheckedFlight r = fly(c);
      REQUIRE(r.status == sim::FlightStatus::Ok);
      REQUIRE(r.monitor);
      INFO("delta - path min = " << offset);
      THEN("the assumption is unknown, not guessed: the flight is neither inside nor outside") {
        CHECK(r.monitor->assume_omega == verify::Tristate::Unknown);
        CHECK(r.monitor->assumptions == verify::Tristate::Unknown);
        CHECK(std::string(r.monitor->omega_unknown_reason).find("within 1e-9") != std::string::npos);
      }
    }
  }
  GIVEN("delta just below the path's minimum") {
    c.checks.omega_bound_min_ud_norm = path_min - 1e-3;
    const verify::CheckedFlight r = fly(c);
    REQUIRE(r.status == sim::FlightStatus::Ok);
    REQUIRE(r.monitor);
    THEN("the flight is inside: the detector does not fire on a path that keeps its distance") {
      CHECK(r.monitor->ud_min_dt_path == Approx(path_min).epsilon(1e-7));
      CHECK(r.monitor->omega_tilde0_bound > 0.0);
      CHECK(r.monitor->assume_omega == verify::Tristate::True);
      CHECK(r.monitor->assumptions == verify::Tristate::True);
    }
  }
}
