// SPEC.md §2 "Rotor dynamics": flights with first-order rotor lag against closed forms, the closed loop
// with lag, and the lag-off path unchanged.
#include <catch2/catch.hpp>

#include <cmath>
#include <sstream>

#include "../support/test_configs.hpp"
#include "../support/checked_flight.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using Eigen::Vector3d;
using Eigen::Vector4d;
using nlohmann::json;

namespace {

constexpr double kTauUp = 0.03, kTauDown = 0.05;  // different, so swapping them is an O(1) error

json lag_vehicle_json(const json& base, double tau_up = kTauUp, double tau_down = kTauDown) {
  json v = base;
  v["rotor_dynamics"] = {{"enabled", true}, {"time_constant_up", tau_up}, {"time_constant_down", tau_down}};
  return v;
}

json at_rest(const Vector3d& w0 = Vector3d::Zero()) {
  return {{"position", {0, 0, 0}},
          {"velocity", {0, 0, 0}},
          {"body_rate", {w0.x(), w0.y(), w0.z()}},
          {"attitude", {{"quaternion", {1, 0, 0, 0}}}}};
}

verify::CheckedFlight fly(const json& doc, sim::TrajectoryLog* log = nullptr) {
  const io::Config c = io::parse_config(doc, "test");
  auto model = test::checked_model(c);
  verify::CheckedSimulator s(model);
  return s.fly(c.initial_state, log);
}

/// Ω(t) = Ω_c + (Ω0 − Ω_c) e^{−t/τ}, τ = τ_up rising, τ_dn falling (SPEC §2 "Rotor dynamics").
double lagged(double w0, double wc, double t) {
  const double tau = wc > w0 ? kTauUp : kTauDown;
  return wc + (w0 - wc) * std::exp(-t / tau);
}
/// ∫_0^t Ω(s) ds of lagged().
double lagged_integral(double w0, double wc, double t) {
  const double tau = wc > w0 ? kTauUp : kTauDown;
  return wc * t + (w0 - wc) * tau * (1.0 - std::exp(-t / tau));
}

}  // namespace

SCENARIO("A rotor-speed step from hover follows the first-order closed form (CVODE and RK4)", "[sim][rotor]") {
  const model::VehicleParams v = io::parse_config(testing::open_loop_json(lag_vehicle_json(testing::impl_vehicle_json()),
                                                                          {0, 0, 0, 0}, at_rest(), 1.0,
                                                                          testing::rk4_json(1)),
                                                  "t")
                                     .vehicle;
  const model::RotorLagPlant plant(v);
  const double Wh = v.hover_rotor_speed(), Wmax = v.max_rotor_speed;
  // Rotor 1 up, rotor 2 down, rotor 3 commanded above Ω_max, rotor 4 below 0: both clamps.
  const Vector4d cmd(900.0, 300.0, 2000.0, -400.0);
  const model::RotorSpeedCommand u = plant.command(cmd);
  REQUIRE(u.rotor_speed == Vector4d(900.0, 300.0, Wmax, 0.0));
  const Vector4d wc = u.rotor_speed;

  struct Case {
    const char* name;
    double tol;  ///< |Ω − closed form| [rad/s] over the flight
  };
  // Measured: CVODE (rtol 1e-9, restarted each period, error ≈ N·rtol·|Ω| at most) 1.4e-5 / 1.9e-5 rad/s;
  // RK4 1.1e-4 with one substep and 4.2e-7 with four (the 4⁴ of a fourth-order method). A factor or sign
  // error in the lag, or τ_up and τ_dn swapped, is O(100) rad/s.
  for (const Case& cs : {Case{"cvode adams", 1e-4}, Case{"cvode bdf", 1e-4}, Case{"rk4 x1", 5e-4}, Case{"rk4 x4", 2e-6}}) {
    GIVEN(std::string("the 17-state plant held at the command for 400 periods of 2.5 ms on ") + cs.name) {
      sim::CvodeSettings st;
      if (std::string(cs.name) == "cvode bdf") st.method = sim::CvodeSettings::Method::Bdf;
      st.initial_step = 1e-5 * std::sqrt(st.rtol / 1e-8);
      sim::RotorLagCvodeIntegrator cvode(plant, st);
      sim::RotorLagRk4Integrator rk4(plant, std::string(cs.name) == "rk4 x4" ? 4 : 1);
      const bool use_cvode = std::string(cs.name).rfind("cvode", 0) == 0;
      model::ExtendedStateVector x = model::ExtendedStateVector::Zero();
      model::set_attitude_WB(x, math::Quat::Identity());
      model::rotor_speed(x) = plant.initial_rotor_speed();
      const double T = 1.0 / 400;
      double worst = 0.0;
      for (int k = 0; k < 400; ++k) {
        const sim::StepResult r = use_cvode ? cvode.advance(x, u, k * T, (k + 1) * T) : rk4.advance(x, u, k * T, (k + 1) * T);
        REQUIRE(r.ok);
        model::normalize_attitude(x);
        for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(model::rotor_speed(x)[i] - lagged(Wh, wc[i], (k + 1) * T)));
      }
      THEN("Ω_i(t) = Ω_cmd + (Ω_h − Ω_cmd) e^{−t/τ} with τ_up rising, τ_dn falling, to the integrator's accuracy") {
        INFO("worst |Ω − closed form| = " << worst << " rad/s");
        CHECK(worst < cs.tol);
      }
      THEN("after 1 s (≥ 20 τ) the clamps are reached: Ω_3 = Ω_max and Ω_4 = 0") {
        CHECK(model::rotor_speed(x)[2] == Approx(Wmax).margin(1e-3));
        CHECK(std::abs(model::rotor_speed(x)[3]) < 1e-3);
        CHECK(model::rotor_speed(x)[2] <= Wmax + 1e-6);  // never beyond the clamp
      }
    }
  }
}

SCENARIO("Through the whole stack, the logged rotor speeds are the lagged states", "[sim][rotor]") {
  GIVEN("an open-loop flight commanding (900, 300, 1250, 0) rad/s from hover") {
    const json doc = testing::open_loop_json(lag_vehicle_json(testing::impl_vehicle_json()), {900, 300, 1250, 0},
                                             at_rest(), 0.5, testing::cvode_json(1e-10, 1e-10));
    sim::TrajectoryLog log;
    const sim::FlightResult r = fly(doc, &log);
    REQUIRE(r.status == sim::FlightStatus::Ok);
    const double Wh = std::sqrt(1.207 * 9.806 / (4 * 1.031e-5));
    const Vector4d wc(900, 300, 1250, 0);
    double worst = 0.0;
    for (const auto& row : log.rows())
      for (int i = 0; i < 4; ++i) worst = std::max(worst, std::abs(row[14 + i] - lagged(Wh, wc[i], row[0])));
    THEN("rotor1..4 of every row equal the closed form, starting at the hover speed") {
      CHECK(log.rows().front()[14] == Approx(Wh).epsilon(1e-15));
      CHECK(worst < 1e-4);
    }
    THEN("f_t of every row is b ΣΩ² of the logged (lagged) speeds") {
      for (const auto& row : log.rows()) {
        const double sum_sq = row[14] * row[14] + row[15] * row[15] + row[16] * row[16] + row[17] * row[17];
        CHECK(row[29] == Approx(1.031e-5 * sum_sq).epsilon(1e-12));
      }
    }
  }
}

SCENARIO("Equal lagged rotors: the climb follows f_t(t) = 4 b Ω(t)²", "[sim][rotor][closed_form]") {
  const double m = 1.5, b = 1.031e-5, g = 9.806, Wh = std::sqrt(m * g / (4 * b)), Wc = 700.0, t = 1.0;
  for (const json& integ : {testing::cvode_json(1e-11, 1e-11), testing::rk4_json(8)}) {
    GIVEN("all rotors stepped from hover to 700 rad/s, level, on " << integ.dump()) {
      const json doc = testing::open_loop_json(lag_vehicle_json(testing::sim_vehicle_json()), {Wc, Wc, Wc, Wc},
                                               at_rest(), t, integ);
      const sim::FlightResult r = fly(doc);
      REQUIRE(r.status == sim::FlightStatus::Ok);
      // Ω = Ω_c + Δ e^{−s/τ}, Δ = Ω_h − Ω_c, τ = τ_up:  v_z(t) = ∫ (4 b Ω²/m − g),  z(t) = ∫ v_z.
      const double D = Wh - Wc, tau = kTauUp, E1 = 1 - std::exp(-t / tau), E2 = 1 - std::exp(-2 * t / tau);
      const double I1 = Wc * Wc * t + 2 * Wc * D * tau * E1 + D * D * tau / 2 * E2;
      const double I2 = Wc * Wc * t * t / 2 + 2 * Wc * D * tau * (t - tau * E1) + D * D * tau / 2 * (t - tau / 2 * E2);
      const double vz = 4 * b / m * I1 - g * t, z = 4 * b / m * I2 - g * t * t / 2;
      const double vz_ideal = (4 * b * Wc * Wc / m - g) * t;  // what the held command would give
      THEN("v_z and z match the closed form; the ideal-rotor answer is far off") {
        INFO("v_z " << model::velocity_W(r.final_state).z() << " closed form " << vz << " ideal " << vz_ideal);
        CHECK(model::velocity_W(r.final_state).z() == Approx(vz).epsilon(1e-8));
        CHECK(model::position_W(r.final_state).z() == Approx(z).epsilon(1e-8));
        CHECK(std::abs(vz - vz_ideal) > 0.1);
        CHECK(model::position_W(r.final_state).head<2>().norm() < 1e-12);
        CHECK(model::body_rate_B(r.final_state).norm() < 1e-12);
      }
    }
  }
}

SCENARIO("The gyroscopic precession uses h_r of the lagged rotor speeds", "[sim][rotor][closed_form]") {
  // Spherical inertia I: Euler's ω × Iω vanishes, and the transverse rate (ω_x, ω_y) rotates at h_r(t)/I:
  // with w = ω_x + i ω_y, ẇ = i (h_r/I) w (G_a = ω × h_r e_z). Rotors 1, 3 at a and 2, 4 at c give no roll or
  // pitch torque; the yaw torque only changes ω_z, which does not enter. So the precession angle is
  // φ(t) = (I_r/I) ∫ Σ s_i Ω_i = (2 I_r/I) ∫ (c(s) − a(s)) ds, with the lagged a(s), c(s).
  json vehicle = testing::impl_vehicle_json();
  const double I = 0.02, Ir = 6e-5, t_end = 0.5, a = 400.0, c = 800.0;
  vehicle["inertia"] = {I, I, I};
  const double Wh = std::sqrt(1.207 * 9.806 / (4 * 1.031e-5));
  const json doc = testing::open_loop_json(lag_vehicle_json(vehicle), {a, c, a, c}, at_rest(Vector3d(1.0, 0, 0)), t_end,
                                           testing::cvode_json(1e-11, 1e-11));
  sim::TrajectoryLog log;
  const sim::FlightResult r = fly(doc, &log);
  REQUIRE(r.status == sim::FlightStatus::Ok);
  double worst = 0.0, worst_if_commanded = 0.0, phi_prev = 0.0, unwrap = 0.0;
  for (const auto& row : log.rows()) {
    const double t = row[0];
    double phi = std::atan2(row[12], row[11]);
    if (phi - phi_prev < -math::kPi) unwrap += 2 * math::kPi;
    phi_prev = phi;
    phi += unwrap;
    const double expected = 2 * Ir / I * (lagged_integral(Wh, c, t) - lagged_integral(Wh, a, t));
    worst = std::max(worst, std::abs(phi - expected));
    worst_if_commanded = std::max(worst_if_commanded, std::abs(phi - 2 * Ir / I * (c - a) * t));
  }
  THEN("φ(t) matches the lagged h_r's integral, not the command's; |ω_xy| stays 1 rad/s") {
    INFO("worst " << worst << " rad, against the command's h_r " << worst_if_commanded << " rad");
    CHECK(worst < 1e-7);
    CHECK(worst_if_commanded > 0.05);
    CHECK(model::body_rate_B(r.final_state).head<2>().norm() == Approx(1.0).epsilon(1e-9));
  }
}

SCENARIO("A closed-loop Kang recovery from 30 degrees converges with rotor lag τ = 0.02 s", "[sim][rotor]") {
  for (const char* integ : {"adams", "bdf", "rk4"}) {
    GIVEN(std::string("configs/tilt30_recovery.json with vehicle.rotor_dynamics τ = 0.02 s on ") + integ) {
      json doc = io::load_config_document(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
      doc["vehicle"]["rotor_dynamics"] = {{"enabled", true}, {"time_constant_up", 0.02}};
      if (std::string(integ) == "bdf") doc["simulation"]["integrator"]["method"] = "bdf";
      if (std::string(integ) == "rk4") doc["simulation"]["integrator"] = testing::rk4_json(1);
      const io::Config cfg = io::parse_config(doc, "tilt30+lag");
      REQUIRE(cfg.vehicle.rotor_dynamics.time_constant_down == 0.02);  // defaults to τ_up
      auto model = test::checked_model(cfg);
      REQUIRE(model->flight().rotor_lag_plant() != nullptr);
      verify::CheckedSimulator s(model);
      sim::TrajectoryLog log;
      const verify::CheckedFlight r = s.fly(cfg.initial_state, &log);
      const sim::FinalErrors e = sim::final_errors(r);
      THEN("the flight ends ok, level and on the reference") {
        INFO(r.message << " position error " << e.position_error << " m, attitude " << e.attitude_error_deg << " deg");
        REQUIRE(r.status == sim::FlightStatus::Ok);
        CHECK(e.position_error < 1e-2);
        CHECK(e.attitude_error_deg < 0.5);
        CHECK(e.body_rate_error < 1e-2);
        REQUIRE(r.monitor);
        CHECK(r.monitor->converged().holds());
      }
      THEN("the rotors really lag: the logged (state) speeds differ from the commands at the start") {
        // At t = 0 the state is at hover while the controller commands the 30° recovery torque.
        const auto& row0 = log.rows().front();
        const double Wh = std::sqrt(1.5 * 9.806 / (4 * 1.031e-5));
        for (int i = 0; i < 4; ++i) CHECK(row0[14 + i] == Approx(Wh).epsilon(1e-15));
      }
    }
  }
}

SCENARIO("With the rotor model off, flights are bit-identical to the ideal-rotor plant", "[sim][rotor]") {
  const std::string path = std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json";
  json doc = io::load_config_document(path);
  doc["simulation"]["duration"] = 2.0;
  json off = doc;
  off["vehicle"]["rotor_dynamics"] = {{"enabled", false}, {"time_constant_up", 0.02}};
  const io::Config a = io::parse_config(doc, "a"), b = io::parse_config(off, "b");
  THEN("the disabled section leaves the resolved config unchanged (no rotor_dynamics key)") {
    CHECK(io::to_json(a) == io::to_json(b));
    CHECK_FALSE(io::to_json(b)["vehicle"].contains("rotor_dynamics"));
  }
  THEN("the trajectories are equal bit for bit, and no rotor-lag plant is built") {
    auto ma = test::checked_model(a), mb = test::checked_model(b);  // with the claims monitor: V is logged too
    CHECK(mb->flight().rotor_lag_plant() == nullptr);
    verify::CheckedSimulator sa(ma), sb(mb);
    sim::TrajectoryLog la, lb;
    sa.fly(a.initial_state, &la);
    sb.fly(b.initial_state, &lb);
    std::ostringstream ca, cb;
    la.write_csv(ca);
    lb.write_csv(cb);
    CHECK(ca.str() == cb.str());
    CHECK(la.rows() == lb.rows());
  }
  THEN("an enabled section round-trips through the resolved config") {
    json on = doc;
    on["vehicle"]["rotor_dynamics"] = {{"time_constant_up", 0.02}, {"time_constant_down", 0.04}};
    const io::Config c = io::parse_config(on, "c");
    const json resolved = io::to_json(c);
    CHECK(resolved["vehicle"]["rotor_dynamics"] ==
          json({{"enabled", true}, {"time_constant_up", 0.02}, {"time_constant_down", 0.04}}));
    CHECK(io::to_json(io::parse_config(resolved, "r")) == resolved);
  }
}

SCENARIO("vehicle.rotor_dynamics is validated with the field named", "[sim][rotor][config]") {
  json doc = testing::open_loop_json(testing::impl_vehicle_json(), {500, 500, 500, 500}, at_rest(), 0.1,
                                     testing::rk4_json(1));
  auto error_of = [&](const json& rd, bool drop_max_speed = false) {
    json d = doc;
    d["vehicle"]["rotor_dynamics"] = rd;
    if (drop_max_speed) d["vehicle"].erase("max_rotor_speed");
    try {
      io::parse_config(d, "c.json");
    } catch (const io::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(error_of({{"time_constant_up", 0.0}}) == "vehicle.rotor_dynamics.time_constant_up: must be > 0 (got 0)");
  CHECK(error_of({{"time_constant_up", 0.02}, {"time_constant_down", -1}}) ==
        "vehicle.rotor_dynamics.time_constant_down: must be > 0 (got -1)");
  CHECK(error_of({{"enabled", true}}).rfind("vehicle.rotor_dynamics.time_constant_up:", 0) == 0);
  CHECK(error_of({{"time_constant_up", 0.02}}, true) ==
        "vehicle.rotor_dynamics: rotor dynamics need vehicle.max_rotor_speed > 0 (the clamp of the command)");
  CHECK(error_of({{"time_constant_upp", 0.02}}).find("did you mean") != std::string::npos);
  CHECK(error_of({{"enabled", false}, {"time_constant_up", -1}}) ==
        "vehicle.rotor_dynamics.time_constant_up: must be > 0 (got -1)");
  CHECK(error_of({{"enabled", false}}, true) == "accepted");
}

SCENARIO("With rotor lag, CVODE flights are bit-identical with the fixed-length (17) and the serial vector",
         "[sim][rotor][fixed_nvector]") {
  for (const char* method : {"adams", "bdf"}) {
    GIVEN(std::string("the 30 degree recovery with τ = 0.02 s on CVODE ") + method) {
      json doc = io::load_config_document(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
      doc["vehicle"]["rotor_dynamics"] = {{"time_constant_up", 0.02}, {"time_constant_down", 0.03}};
      doc["simulation"]["duration"] = 2.0;
      doc["simulation"]["integrator"]["method"] = method;
      json serial = doc;
      serial["simulation"]["integrator"]["vector"] = "serial";
      sim::TrajectoryLog a, b;
      const sim::FlightResult ra = fly(doc, &a), rb = fly(serial, &b);
      THEN("every logged value and the work counters are equal") {
        REQUIRE(ra.status == sim::FlightStatus::Ok);
        CHECK(a.rows() == b.rows());
        CHECK(ra.integrator.steps == rb.integrator.steps);
        CHECK(ra.integrator.rhs_evals == rb.integrator.rhs_evals);
      }
    }
  }
}

namespace {
/// Max over the logged rows of |x − x_ref| (position, columns 1..3) and of max_i |Ω_i − Ω_ref,i| (14..17).
std::pair<double, double> max_errors(const sim::TrajectoryLog& a, const sim::TrajectoryLog& ref) {
  REQUIRE(a.rows().size() == ref.rows().size());
  double dp = 0, dw = 0;
  for (std::size_t k = 0; k < a.rows().size(); ++k) {
    const auto &x = a.rows()[k], &y = ref.rows()[k];
    dp = std::max(dp, std::sqrt((x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]) + (x[3] - y[3]) * (x[3] - y[3])));
    for (int i = 14; i < 18; ++i) dw = std::max(dw, std::abs(x[i] - y[i]));
  }
  return {dp, dw};
}
json with_factor(json d, double f) {
  d["simulation"]["integrator"]["rotor_speed_tolerance_factor"] = f;
  return d;
}
}  // namespace

SCENARIO("simulation.integrator.rotor_speed_tolerance_factor loosens the rotor speeds' error test only",
         "[sim][rotor][tolerance]") {
  json doc = io::load_config_document(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
  doc["simulation"]["duration"] = 2.0;
  doc["simulation"]["output_rate_hz"] = 400;  // every controller sample
  json lag = doc;
  lag["vehicle"]["rotor_dynamics"] = {{"time_constant_up", 0.02}, {"time_constant_down", 0.02}};

  THEN("with ideal rotors it changes nothing: factors 1, 10 and 1000 fly bit for bit alike, no key is resolved") {
    sim::TrajectoryLog a, b, c;
    const sim::FlightResult ra = fly(with_factor(doc, 1), &a), rb = fly(with_factor(doc, 1000), &b), rc = fly(doc, &c);
    CHECK(a.rows() == b.rows());
    CHECK(a.rows() == c.rows());
    CHECK(ra.integrator.steps == rb.integrator.steps);
    CHECK(ra.integrator.steps == rc.integrator.steps);
    CHECK_FALSE(io::to_json(io::parse_config(with_factor(doc, 1000), "d"))["simulation"]["integrator"].contains(
        "rotor_speed_tolerance_factor"));
  }
  THEN("with rotor lag, factor 1 is the error test of the other 13 components: the one-pass weights (fixed-length "
       "vector) give the flight of CVODE's scalar tolerances (serial vector, CVodeSStolerances) bit for bit") {
    for (const char* method : {"adams", "bdf"}) {
      INFO(method);
      json d = with_factor(lag, 1);
      d["simulation"]["integrator"]["method"] = method;
      json serial = d;
      serial["simulation"]["integrator"]["vector"] = "serial";
      sim::TrajectoryLog a, b;
      const sim::FlightResult ra = fly(d, &a), rb = fly(serial, &b);
      REQUIRE(ra.status == sim::FlightStatus::Ok);
      CHECK(a.rows() == b.rows());
      CHECK(ra.integrator.steps == rb.integrator.steps);
      CHECK(ra.integrator.rhs_evals == rb.integrator.rhs_evals);
    }
  }
  THEN("with rotor lag, the default 10 takes fewer steps than 1 and both stay within 1e-6 m of a rtol 1e-12 reference") {
    json tight = with_factor(lag, 1);
    tight["simulation"]["integrator"]["rtol"] = 1e-12;
    tight["simulation"]["integrator"]["atol"] = 1e-14;
    sim::TrajectoryLog ref, l1, l10;
    fly(tight, &ref);
    const sim::FlightResult r1 = fly(with_factor(lag, 1), &l1), r10 = fly(lag, &l10);
    REQUIRE(r1.status == sim::FlightStatus::Ok);
    REQUIRE(r10.status == sim::FlightStatus::Ok);
    CHECK(l1.rows() != l10.rows());  // the weights did change
    CHECK(r10.integrator.steps < r1.integrator.steps);
    const auto [p1, w1] = max_errors(l1, ref);
    const auto [p10, w10] = max_errors(l10, ref);
    INFO("factor 1: " << p1 << " m, " << w1 << " rad/s; factor 10: " << p10 << " m, " << w10 << " rad/s");
    CHECK(p1 < 1e-6);
    CHECK(p10 < 1e-6);
    CHECK(w10 < 1e-4);  // rad/s, of Ω ≈ 600 rad/s
  }
  THEN("it is resolved with rotor lag on CVODE (default 10) and round-trips") {
    const json resolved = io::to_json(io::parse_config(lag, "l"));
    CHECK(resolved["simulation"]["integrator"]["rotor_speed_tolerance_factor"] == 10.0);
    const json r3 = io::to_json(io::parse_config(with_factor(lag, 3), "l3"));
    CHECK(r3["simulation"]["integrator"]["rotor_speed_tolerance_factor"] == 3.0);
    CHECK(io::to_json(io::parse_config(r3, "r")) == r3);
  }
  THEN("a factor outside [1, 1000] is an error naming the field") {
    for (double f : {0.5, 0.0, -1.0, 1001.0}) {
      INFO(f);
      std::string what = "accepted";
      try {
        io::parse_config(with_factor(lag, f), "c.json");
      } catch (const io::ConfigError& e) {
        what = e.what();
      }
      CHECK(what.rfind("simulation.integrator.rotor_speed_tolerance_factor: must be in [1, 1000]", 0) == 0);
    }
  }
}
