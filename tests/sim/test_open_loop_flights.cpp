// Issue 2: open-loop flights through the whole stack (config → plant → integrator → loop),
// against conserved quantities and closed-form solutions.
#include <catch2/catch.hpp>
#include <cmath>

#include "../support/test_configs.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using Eigen::Vector3d;
using nlohmann::json;

namespace {

sim::FlightResult fly(const json& doc, sim::TrajectoryLog* log = nullptr) {
  const io::Config c = io::parse_config(doc, "test");
  auto model = std::make_shared<const sim::FlightModel>(c);
  sim::Simulator s(model);
  return s.fly(c.initial_state, log);
}

json state(const Vector3d& x, const Vector3d& v, const Vector3d& w, const json& attitude) {
  return {{"position", {x.x(), x.y(), x.z()}},
          {"velocity", {v.x(), v.y(), v.z()}},
          {"body_rate", {w.x(), w.y(), w.z()}},
          {"attitude", attitude}};
}

}  // namespace

SCENARIO("Torque-free tumbling conserves angular momentum and energy", "[sim][conservation]") {
  GIVEN("rotors stopped and a body rate about no principal axis (asymmetric inertia)") {
    const Vector3d w0(3.0, -2.0, 5.0);
    const json att = {{"axis_angle", {{"axis", {0.3, 1, -0.2}}, {"angle_deg", 40}}}};
    const json doc = testing::open_loop_json(testing::impl_vehicle_json(), {0, 0, 0, 0},
                                    state(Vector3d::Zero(), Vector3d::Zero(), w0, att), 10.0,
                                    testing::cvode_json(1e-12, 1e-14));
    sim::TrajectoryLog log;
    const sim::FlightResult r = fly(doc, &log);
    REQUIRE(r.status == sim::FlightStatus::Ok);
    const Vector3d I(0.01267, 0.01239, 0.02359);
    auto L_W = [&](const sim::TrajectoryLog::Row& row) {
      const math::Quat q = math::quat(row[7], row[8], row[9], row[10]);
      const Vector3d w(row[11], row[12], row[13]);
      return Vector3d(math::rotation(q) * I.cwiseProduct(w));
    };
    auto energy = [&](const sim::TrajectoryLog::Row& row) {
      const Vector3d w(row[11], row[12], row[13]);
      return 0.5 * w.dot(I.cwiseProduct(w));
    };
    const Vector3d L0 = L_W(log.rows().front());
    const double E0 = energy(log.rows().front());
    double worst_L = 0, worst_E = 0, worst_q = 0, max_dw = 0;
    for (const auto& row : log.rows()) {
      worst_L = std::max(worst_L, (L_W(row) - L0).norm() / L0.norm());
      worst_E = std::max(worst_E, std::abs(energy(row) - E0) / E0);
      worst_q = std::max(worst_q, std::abs(Eigen::Vector4d(row[7], row[8], row[9], row[10]).norm() - 1.0));
      max_dw = std::max(max_dw, (Vector3d(row[11], row[12], row[13]) - w0).norm());
    }
    THEN("inertial R(q) I ω and ½ ωᵀ I ω stay constant to 1e-8 and |q| = 1") {
      CHECK(worst_L < 1e-8);
      CHECK(worst_E < 1e-8);
      CHECK(worst_q < 1e-12);
      CHECK(max_dw > 0.1);  // the body rate really tumbles: the test is not trivially satisfied
    }
  }
}

SCENARIO("Spinning rotors: total angular momentum R(q)(I ω + h_r e_z) is conserved", "[sim][conservation]") {
  // Rotors 2 and 4 at one speed, 1 and 3 at another such that τ = 0 exactly is impossible with
  // κ > 0 unless Σ s_i Ω_i² = 0; choose Ω1 = Ω2 = Ω3 = Ω4 (τ = 0) with net h_r = 0 — trivial. Instead
  // use the plant directly with τ = 0 and h_r ≠ 0 through a constant-speed command with τ cancelled:
  // Ω = (a, c, a, c) gives τ_z = 2κ(a² − c²) ≠ 0. So drive the plant with RK4 directly.
  model::VehicleParams v;
  v.mass = 1.207;
  v.inertia = Vector3d(0.01267, 0.01239, 0.02359);
  v.arm_length = 0.225;
  v.thrust_coefficient = 1.031e-5;
  v.torque_coefficient = 1.973e-6;
  v.rotor_inertia = 6e-5;
  const model::QuadrotorPlant plant(v);
  model::PlantInput u;
  u.h_r = 0.06;
  sim::Rk4Integrator rk4(plant, 20);
  model::StateVector x = model::make_state(Vector3d::Zero(), Vector3d::Zero(), math::Quat::Identity(),
                                           Vector3d(2.0, -1.0, 0.5));
  auto H_W = [&](const model::StateVector& s, double sign) {
    const Vector3d w = model::body_rate_B(s);
    return Vector3d(math::rotation(model::attitude_WB(s)) * (v.inertia.cwiseProduct(w) + sign * Vector3d(0, 0, u.h_r)));
  };
  const Vector3d H0 = H_W(x, +1), Hwrong0 = H_W(x, -1);
  double worst = 0, worst_wrong = 0;
  for (int k = 0; k < 4000; ++k) {
    rk4.advance(x, u, k / 400.0, (k + 1) / 400.0);
    model::normalize_attitude(x);
    worst = std::max(worst, (H_W(x, +1) - H0).norm() / H0.norm());
    worst_wrong = std::max(worst_wrong, (H_W(x, -1) - Hwrong0).norm() / Hwrong0.norm());
  }
  CHECK(worst < 1e-9);
  CHECK(worst_wrong > 1e-2);  // with G_a's sign reversed the conserved quantity would be this one
}

SCENARIO("Free fall and constant thrust against closed form", "[sim][closed_form]") {
  GIVEN("rotors stopped, an initial velocity") {
    const Vector3d x0(1, -2, 50), v0(3, 1, 2);
    const json doc = testing::open_loop_json(testing::sim_vehicle_json(), {0, 0, 0, 0},
                                    state(x0, v0, Vector3d::Zero(), {{"quaternion", {1, 0, 0, 0}}}), 3.0,
                                    testing::cvode_json(1e-13, 1e-13));
    const sim::FlightResult r = fly(doc);
    const double t = 3.0, g = 9.806;
    const Vector3d expected = x0 + v0 * t - 0.5 * g * t * t * Vector3d::UnitZ();
    // CVODE restarted every period commits ≈ rtol·|x| per period (measured: the error scales linearly
    // with rtol), so over N = 1200 periods at |x| ≤ 56 m the bound is 2·N·rtol·|x| ≈ 1.3e-8 m.
    THEN("x(t) = x0 + v0 t − ½ g t² e_z") { CHECK((model::position_W(r.final_state) - expected).norm() < 1.3e-8); }
  }
  GIVEN("equal rotor speeds (no torque) and a tilted attitude") {
    const double W = 700.0, m = 1.5, b = 1.031e-5, g = 9.806, t = 2.0;
    const math::Quat q0 = math::q_axis(Vector3d(1, 2, 0).normalized(), 0.6);
    const json att = {{"quaternion", {q0.w(), q0.x(), q0.y(), q0.z()}}};
    const json doc = testing::open_loop_json(testing::sim_vehicle_json(), {W, W, W, W},
                                    state(Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(), att), t,
                                    testing::cvode_json(1e-13, 1e-13));
    const sim::FlightResult r = fly(doc);
    // Constant acceleration a = (4 b Ω²/m) R(q0) e_z − g e_z, computed from the SPEC §0 matrix.
    const Vector3d a = 4 * b * W * W / m * Vector3d(2 * (q0.x() * q0.z() + q0.w() * q0.y()),
                                                    2 * (q0.y() * q0.z() - q0.w() * q0.x()),
                                                    1 - 2 * (q0.x() * q0.x() + q0.y() * q0.y())) -
                       g * Vector3d::UnitZ();
    THEN("x(t) = ½ a t² and the attitude stays put") {
      CHECK((model::position_W(r.final_state) - 0.5 * a * t * t).norm() < 1e-8);  // 2·800·1e-13·|x|, |x| ≈ 25 m
      CHECK((model::velocity_W(r.final_state) - a * t).norm() < 1e-9);
      CHECK(model::attitude_WB(r.final_state).angularDistance(q0) < 1e-12);
    }
  }
}

SCENARIO("Hover rotor speeds hold a hover", "[sim][closed_form]") {
  const double Wh = std::sqrt(1.5 * 9.806 / (4 * 1.031e-5));
  const json doc = testing::open_loop_json(testing::sim_vehicle_json(), {Wh, Wh, Wh, Wh},
                                  state(Vector3d(0, 0, 5), Vector3d::Zero(), Vector3d::Zero(),
                                        {{"quaternion", {1, 0, 0, 0}}}),
                                  10.0, testing::cvode_json(1e-10, 1e-12));
  sim::TrajectoryLog log;
  const sim::FlightResult r = fly(doc, &log);
  double worst = 0;
  for (const auto& row : log.rows()) worst = std::max(worst, (Vector3d(row[1], row[2], row[3]) - Vector3d(0, 0, 5)).norm());
  CHECK(worst < 1e-9);
  CHECK(r.status == sim::FlightStatus::Ok);
}

SCENARIO("A pure yaw spin-up matches ω_z(t) = τ_z t / I_zz", "[sim][closed_form]") {
  // Ω = (a, c, a, c): τ_x = τ_y = 0, τ_z = 2κ(a² − c²); I_r = 0 in the simulation vehicle.
  const double a = 620.0, c = 580.0, kappa = 1.973e-6, Izz = 0.0362, t = 4.0;
  const json doc = testing::open_loop_json(testing::sim_vehicle_json(), {a, c, a, c},
                                  state(Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero(),
                                        {{"quaternion", {1, 0, 0, 0}}}),
                                  t, testing::cvode_json(1e-10, 1e-12));
  const sim::FlightResult r = fly(doc);
  const double tau_z = 2 * kappa * (a * a - c * c);
  const Vector3d w = model::body_rate_B(r.final_state);
  CHECK(w.z() == Approx(tau_z * t / Izz).epsilon(1e-9));
  CHECK(std::abs(w.x()) + std::abs(w.y()) < 1e-12);
  // Heading ψ(t) = ½ (τ_z/I_zz) t².
  CHECK(math::wrap(math::heading(model::attitude_WB(r.final_state))) ==
        Approx(math::wrap(0.5 * tau_z / Izz * t * t)).epsilon(1e-8));
}

SCENARIO("CVODE and RK4 agree on the same open-loop flight", "[sim][cross_check]") {
  const json st = state(Vector3d::Zero(), Vector3d(1, 0, 0), Vector3d(0.5, -0.3, 1.0),
                        {{"axis_angle", {{"axis", {1, 1, 0}}, {"angle_deg", 30}}}});
  const json rotors = {560, 540, 530, 550};
  const sim::FlightResult cv = fly(testing::open_loop_json(testing::impl_vehicle_json(), rotors, st, 2.0, testing::cvode_json(1e-10, 1e-12)));
  const sim::FlightResult rk = fly(testing::open_loop_json(testing::impl_vehicle_json(), rotors, st, 2.0, testing::rk4_json(4)));
  const sim::FlightResult cv_loose = fly(testing::open_loop_json(testing::impl_vehicle_json(), rotors, st, 2.0, testing::cvode_json(1e-5, 1e-7)));
  const double d = (cv.final_state - rk.final_state).norm();
  // RK4 at h = T/4 = 6.25e-4 s has local error O(h⁵ |f⁽⁵⁾|); over 3200 steps a few 1e-9 is expected.
  CHECK(d < 1e-7);
  CHECK(d > 0.0);
  // A loose CVODE tolerance must be visibly less accurate than the tight one (the tolerance is used).
  CHECK((cv_loose.final_state - cv.final_state).norm() > 10 * d);
  CHECK(cv.integrator.steps > 0);
  CHECK(rk.integrator.rhs_evals == 4L * 4 * 800);
}

SCENARIO("BDF + Newton agrees with Adams", "[sim][cross_check]") {
  const json st = state(Vector3d::Zero(), Vector3d(1, 0, 0), Vector3d(0.5, -0.3, 1.0),
                        {{"axis_angle", {{"axis", {1, 1, 0}}, {"angle_deg", 30}}}});
  const json rotors = {560, 540, 530, 550};
  const sim::FlightResult ad = fly(testing::open_loop_json(testing::impl_vehicle_json(), rotors, st, 1.0, testing::cvode_json(1e-10, 1e-12)));
  const sim::FlightResult bdf = fly(testing::open_loop_json(testing::impl_vehicle_json(), rotors, st, 1.0, testing::cvode_json(1e-10, 1e-12, "bdf")));
  CHECK((ad.final_state - bdf.final_state).norm() < 1e-6);
}

SCENARIO("A flight that exhausts a step budget ends with solver_failure and a message", "[sim][robustness]") {
  const json st = state(Vector3d::Zero(), Vector3d::Zero(), Vector3d(3, -2, 5), {{"quaternion", {1, 0, 0, 0}}});
  GIVEN("a per-period CVODE budget too small for the tolerance") {
    json integ = testing::cvode_json(1e-12, 1e-14);
    integ["max_steps_per_period"] = 10;
    const sim::FlightResult r = fly(testing::open_loop_json(testing::impl_vehicle_json(), {0, 0, 0, 0}, st, 1.0, integ));
    CHECK(r.status == sim::FlightStatus::SolverFailure);
    CHECK(r.message.find("CV_TOO_MUCH_WORK") != std::string::npos);
    CHECK(r.t_integrator_failure < 0.01);
    // The RK4 continuation that tells divergence from a numerical failure flew on and did not diverge
    // (the open-loop flight tumbles at 6 rad/s, far inside the limits).
    CHECK(r.message.find("without diverging") != std::string::npos);
    CHECK(r.fallback_periods > 0);
  }
  GIVEN("a flight-wide step budget") {
    json doc = testing::open_loop_json(testing::impl_vehicle_json(), {0, 0, 0, 0}, st, 1.0, testing::cvode_json(1e-8, 1e-10));
    doc["simulation"]["max_total_steps"] = 100;
    const sim::FlightResult r = fly(doc);
    CHECK(r.status == sim::FlightStatus::SolverFailure);
    CHECK(r.message.find("max_total_steps") != std::string::npos);
    CHECK(r.integrator.steps > 100);
    CHECK(r.t_end < 1.0);
  }
  GIVEN("divergence bounds") {
    json doc = testing::open_loop_json(testing::impl_vehicle_json(), {1200, 0, 1200, 0}, st, 2.0, testing::rk4_json(1));
    doc["simulation"]["divergence"] = {{"max_velocity", 5.0}};
    const sim::FlightResult r = fly(doc);
    CHECK(r.status == sim::FlightStatus::Diverged);
    CHECK(r.message.find("max_velocity") != std::string::npos);
  }
}
