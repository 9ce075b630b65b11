// Lee, Leok & McClamroch, CDC 2010: the geometric controller of include/quadsim/control/lee/lee_controller.hpp.
// Hover equilibrium, the small-angle linearisation (by hand, with and without the trajectory-coupling terms),
// q vs −q, sign cases, Ψ's closed form, the analytic R_d derivatives against finite differences along the
// continuous closed loop, the gain scaling, the failure case and a sampled 30° tilt recovery.
#include <catch2/catch.hpp>

#include "../support/test_configs.hpp"
#include <cmath>
#include <type_traits>

#include "quadsim/control/lee/lee_controller.hpp"
#include "quadsim/model/plant.hpp"

using namespace quadsim;
using control::LeeController;
using control::LeeParams;
using control::LeeTerms;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Eigen::Vector4d;

namespace {

constexpr double kT = 1.0 / 400.0;  // controller period [s]

// configs/vehicles/paper_simulation.json (the default study's vehicle, I_r = 0).
model::VehicleParams sim_vehicle() { return testing::sim_vehicle(); }

// Lee's example vehicle (J_x ≠ J_y, so an axis mix-up shows).
model::VehicleParams paper_vehicle() {
  model::VehicleParams v = sim_vehicle();
  v.mass = 4.34;
  v.inertia = Vector3d(0.0820, 0.0845, 0.1377);
  v.thrust_coefficient = 4.0e-5;
  return v;
}

control::Reference hover(const Vector3d& p, double psi0 = 0.0) {
  return control::Reference(control::HoverReference{p}, control::HeadingReference{psi0, 0.0});
}

control::Reference circle(double psi0 = 0.3, double psi_rate = 0.4) {
  control::CircleReference c;
  c.x0 = Vector3d(0.2, -0.1, 1.0);
  c.radius = 2.0;
  c.angular_rate = 1.0;
  return control::Reference(c, control::HeadingReference{psi0, psi_rate});
}

LeeTerms terms(const LeeController& ctrl, double t, const model::StateVector& x) {
  LeeTerms o;
  REQUIRE(ctrl.law(t, x, ctrl.initial_state(x, 0.0), o));
  return o;
}

model::StateVector at_rest(const Vector3d& p, const math::Quat& q, const Vector3d& w = Vector3d::Zero()) {
  return model::make_state(p, Vector3d::Zero(), q, w);
}

/// (R_dᵀ S)^∨ of the skew part: Ω from Ṙ = R Ω̂.
Vector3d vee_of(const Matrix3d& R, const Matrix3d& S) {
  const Matrix3d M = R.transpose() * S;
  return 0.5 * Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
}

/// One RK4 step of the plant under a held input.
model::StateVector rk4(const model::QuadrotorPlant& plant, const model::StateVector& x, const model::PlantInput& u,
                       double h) {
  model::StateVector k1, k2, k3, k4;
  plant.derivatives(x.data(), u, k1.data());
  const model::StateVector x2 = x + 0.5 * h * k1;
  plant.derivatives(x2.data(), u, k2.data());
  const model::StateVector x3 = x + 0.5 * h * k2;
  plant.derivatives(x3.data(), u, k3.data());
  const model::StateVector x4 = x + h * k3;
  plant.derivatives(x4.data(), u, k4.data());
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

/// One RK4 step of the CONTINUOUS closed loop (the law evaluated inside the right-hand side, no hold).
model::StateVector rk4_closed_loop(const LeeController& ctrl, const model::QuadrotorPlant& plant, double t,
                                   const model::StateVector& x, double h) {
  auto rhs = [&](double tt, const model::StateVector& xx) {
    LeeTerms o;
    REQUIRE(ctrl.law(tt, xx, LeeController::State{}, o));
    control::ControlOutput out;
    control::actuate(ctrl.vehicle(), ctrl.mixer(), control::Actuator::Ideal, o.f, o.M_B, out);
    model::StateVector d;
    plant.derivatives(xx.data(), out.plant, d.data());
    return d;
  };
  const model::StateVector k1 = rhs(t, x);
  const model::StateVector k2 = rhs(t + 0.5 * h, x + 0.5 * h * k1);
  const model::StateVector k3 = rhs(t + 0.5 * h, x + 0.5 * h * k2);
  const model::StateVector k4 = rhs(t + h, x + h * k3);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace

SCENARIO("Lee: the hover equilibrium is a fixed point of the law", "[lee]") {
  GIVEN("the default study's vehicle, the paper's gains scaled to it and a hover reference with a heading") {
    const model::VehicleParams v = sim_vehicle();
    const LeeController ctrl(v, LeeParams::scaled_from_paper(v), hover(Vector3d(0.5, -0.2, 1.0), 0.3), kT);
    const model::StateVector x = at_rest(Vector3d(0.5, -0.2, 1.0), math::q_z(0.3));
    WHEN("the vehicle sits at the reference with zero error") {
      LeeController::State st = ctrl.initial_state(x, 0.0);
      control::ControlOutput out;
      control::Diagnostics diag;
      REQUIRE(ctrl.update(0.0, x, st, out, diag));
      const LeeTerms o = terms(ctrl, 0.0, x);
      THEN("f = m g, M = 0 and every rotor turns at sqrt(m g / 4b)") {
        const double mg = v.mass * v.gravity;
        CHECK(out.plant.f_t == Approx(mg).epsilon(1e-14));
        CHECK(out.plant.tau_B.norm() < 1e-13);
        const double hover_speed = std::sqrt(mg / (4.0 * v.thrust_coefficient));
        for (int i = 0; i < 4; ++i) CHECK(out.rotor_speed[i] == Approx(hover_speed).epsilon(1e-13));
        CHECK(o.Psi == Approx(0.0).margin(1e-15));
        CHECK(o.e_R_B.norm() < 1e-15);
        CHECK(o.e_Omega_B.norm() < 1e-15);
        CHECK((o.R_d - math::rotation(math::q_z(0.3))).norm() < 1e-15);
      }
      THEN("the generic diagnostics carry the desired signals and the thrust vector per unit mass") {
        CHECK((diag.x_d_W - Vector3d(0.5, -0.2, 1.0)).norm() == 0.0);
        CHECK(diag.psi_d == 0.3);
        CHECK((diag.u_d_W - Vector3d(0, 0, v.gravity)).norm() < 1e-14);
        CHECK(diag.ud_norm == Approx(v.gravity).epsilon(1e-15));
        CHECK(diag.attitude_error_deg() == Approx(0.0).margin(1e-6));
        CHECK(diag.rate_error == 0.0);
        // Only the generic diagnostics: no quaternion-law columns (q̃, ω̃_r, the flip) in trajectory.csv.
        CHECK(std::is_same_v<LeeController::DiagnosticsType, control::Diagnostics>);
        CHECK(std::isnan(control::law_columns(diag).attitude_error_wxyz[0]));
        CHECK(st.k == 1);
      }
    }
  }
}

SCENARIO("Lee: the small-angle linearisation at hover matches the hand derivation", "[lee]") {
  // Body-frame perturbations R = R_d exp(ε ê_i), Ω = δ e_i about hover at heading ψ = 0.3 (the result is in
  // body axes and must not depend on ψ). Central differences, ε = 1e-6.
  const model::VehicleParams v = paper_vehicle();
  const Vector3d p0(0.1, 0.2, 0.3);
  const double psi = 0.3, eps = 1e-6;
  auto jacobians = [&](const LeeParams& gains, Matrix3d& dM_datt, Matrix3d& dM_drate, Matrix3d& dA_dx,
                       Matrix3d& dA_dv) {
    const LeeController ctrl(v, gains, hover(p0, psi), kT);
    for (int i = 0; i < 3; ++i) {
      const Vector3d a = Vector3d::Unit(i);
      const math::Quat qp = math::q_z(psi) * math::q_axis(a, eps), qm = math::q_z(psi) * math::q_axis(a, -eps);
      dM_datt.col(i) = (terms(ctrl, 0.0, at_rest(p0, qp)).M_B - terms(ctrl, 0.0, at_rest(p0, qm)).M_B) / (2 * eps);
      dM_drate.col(i) = (terms(ctrl, 0.0, at_rest(p0, math::q_z(psi), eps * a)).M_B -
                         terms(ctrl, 0.0, at_rest(p0, math::q_z(psi), -eps * a)).M_B) /
                        (2 * eps);
      dA_dx.col(i) = (terms(ctrl, 0.0, at_rest(p0 + eps * a, math::q_z(psi))).A_W -
                      terms(ctrl, 0.0, at_rest(p0 - eps * a, math::q_z(psi))).A_W) /
                     (2 * eps);
      const auto xv = [&](double s) { return model::make_state(p0, s * eps * a, math::q_z(psi), Vector3d::Zero()); };
      dA_dv.col(i) = (terms(ctrl, 0.0, xv(1.0)).A_W - terms(ctrl, 0.0, xv(-1.0)).A_W) / (2 * eps);
    }
  };
  const LeeParams paper = LeeParams::scaled_from_paper(v);  // the paper's own gains on the paper's vehicle
  Matrix3d dM_datt, dM_drate, dA_dx, dA_dv;

  GIVEN("the attitude loop alone (k_x = k_v = 0: A is constant, so Ω_d = Ω̇_d = 0)") {
    LeeParams g = paper;
    g.k_x = g.k_v = 0.0;
    jacobians(g, dM_datt, dM_drate, dA_dx, dA_dv);
    THEN("∂M/∂(attitude error) = −k_R I and ∂M/∂Ω = −k_Ω I") {
      INFO("dM/datt =\n" << dM_datt << "\ndM/drate =\n" << dM_drate);
      CHECK((dM_datt + g.k_R * Matrix3d::Identity()).norm() < 1e-7 * g.k_R);
      CHECK((dM_drate + g.k_Omega * Matrix3d::Identity()).norm() < 1e-7 * g.k_R);
    }
  }
  GIVEN("the paper's gains") {
    jacobians(paper, dM_datt, dM_drate, dA_dx, dA_dv);
    const double m = v.mass, kx = paper.k_x, kv = paper.k_v, kR = paper.k_R, kW = paper.k_Omega;
    const Vector3d& J = v.inertia;
    THEN("∂A/∂x = −k_x I and ∂A/∂v = −k_v I") {
      CHECK((dA_dx + kx * Matrix3d::Identity()).norm() < 1e-7 * kx);
      CHECK((dA_dv + kv * Matrix3d::Identity()).norm() < 1e-7 * kx);
    }
    THEN("a roll/pitch error ε also moves b3_d: ∂M_i/∂ε_i = −k_R − k_Ω k_v/m − J_i k_x/m; yaw: −k_R") {
      // Tilt ε about body x: the thrust gains a −y component g ε, so ė_v = −g ε e_y and Ȧ = k_v m g ε e_y/m·…:
      // ḃ3_d = (k_v ε/m) e_y, Ω_d = b3_d × ḃ3_d = −(k_v/m) ε e_x (e_Ω = +(k_v/m) ε e_x); Ä = −k_x ė_v gives
      // Ω̇_d = −(k_x/m) ε e_x, entering M through +J RᵀR_d Ω̇_d. Same about y with J_y.
      Matrix3d expected = Matrix3d::Zero();
      expected(0, 0) = -kR - kW * kv / m - J.x() * kx / m;
      expected(1, 1) = -kR - kW * kv / m - J.y() * kx / m;
      expected(2, 2) = -kR;
      INFO("dM/datt =\n" << dM_datt << "\nexpected =\n" << expected);
      CHECK((dM_datt - expected).norm() < 1e-6 * kR);
    }
    THEN("a roll/pitch rate δ adds the b3_d acceleration: ∂M_i/∂Ω_i = −k_Ω − J_i k_v/m; yaw rate: −k_Ω") {
      // Ω = δ e_x turns the thrust: ë_v = g (e_x × e_z) δ = −g δ e_y, Ä = −k_v m ë_v/m, Ω̇_d = −(k_v/m) δ e_x.
      Matrix3d expected = Matrix3d::Zero();
      expected(0, 0) = -kW - J.x() * kv / m;
      expected(1, 1) = -kW - J.y() * kv / m;
      expected(2, 2) = -kW;
      INFO("dM/drate =\n" << dM_drate << "\nexpected =\n" << expected);
      CHECK((dM_drate - expected).norm() < 1e-6 * kR);
    }
  }
}

SCENARIO("Lee: q and −q give identical outputs", "[lee]") {
  GIVEN("a generic state on a circle with a turning heading, and the same state with the quaternion negated") {
    const model::VehicleParams v = sim_vehicle();
    const LeeController ctrl(v, LeeParams::scaled_from_paper(v), circle(), kT);
    const math::Quat q = math::normalized(math::quat(0.8, 0.3, -0.4, 0.2));
    const math::Quat mq = math::quat(-q.w(), -q.x(), -q.y(), -q.z());
    const Vector3d p(0.3, -0.7, 1.2), vel(0.4, 0.1, -0.3), w(0.5, -0.3, 0.8);
    const model::StateVector x1 = model::make_state(p, vel, q, w), x2 = model::make_state(p, vel, mq, w);
    WHEN("both are evaluated") {
      LeeController::State s1, s2;
      control::ControlOutput o1, o2;
      control::Diagnostics d1, d2;
      REQUIRE(ctrl.update(1.3, x1, s1, o1, d1));
      REQUIRE(ctrl.update(1.3, x2, s2, o2, d2));
      THEN("every output is bitwise equal (R(q) is quadratic in q, normalisation commutes with the sign)") {
        CHECK(o1.plant.f_t == o2.plant.f_t);
        CHECK(o1.plant.tau_B == o2.plant.tau_B);
        CHECK(o1.rotor_speed_sq == o2.rotor_speed_sq);
        CHECK(o1.rotor_speed == o2.rotor_speed);
        CHECK(d1.rate_error == d2.rate_error);
        CHECK(d1.attitude_error_deg() == d2.attitude_error_deg());
        CHECK(o1.plant.tau_B.norm() > 0.1);  // not a trivially zero case
      }
    }
  }
}

SCENARIO("Lee: restoring signs", "[lee]") {
  const model::VehicleParams v = sim_vehicle();
  const LeeParams g = LeeParams::scaled_from_paper(v);
  const Vector3d p0(0.0, 0.0, 1.0);
  const LeeController ctrl(v, g, hover(p0), kT);
  GIVEN("a 10° tilt about +x at the reference") {
    const LeeTerms o = terms(ctrl, 0.0, at_rest(p0, math::q_axis(Vector3d::UnitX(), 10.0 * math::kPi / 180.0)));
    THEN("the torque is about −x and the other axes are untouched") {
      CHECK(o.e_R_B.x() == Approx(std::sin(10.0 * math::kPi / 180.0)).epsilon(1e-14));
      CHECK(o.M_B.x() < -0.9 * g.k_R * o.e_R_B.x());
      CHECK(std::abs(o.M_B.y()) < 1e-12);
      CHECK(std::abs(o.M_B.z()) < 1e-12);
    }
  }
  GIVEN("a level vehicle 0.5 m on the +x side of the reference") {
    const LeeTerms o = terms(ctrl, 0.0, at_rest(p0 + Vector3d(0.5, 0, 0), math::Quat::Identity()));
    THEN("the desired thrust tilts toward −x and the torque turns the body z axis that way (about −y)") {
      CHECK(o.A_W.x() == Approx(-g.k_x * 0.5).epsilon(1e-14));
      CHECK(o.b3_d_W.x() < 0.0);
      CHECK(std::abs(o.b3_d_W.y()) < 1e-15);
      CHECK(o.e_R_B.y() > 0.0);  // R_dᵀR is a rotation about +y
      CHECK(o.M_B.y() < 0.0);
      CHECK(std::abs(o.M_B.x()) < 1e-12);
      CHECK(o.f == Approx(v.mass * v.gravity).epsilon(1e-14));  // A · e_z: the vertical part only
    }
  }
}

SCENARIO("Lee: Ψ = 1 − cos θ and e_R = sin θ a for a rotation by θ about a", "[lee]") {
  const model::VehicleParams v = sim_vehicle();
  const double psi = -0.7;
  const Vector3d p0(1.0, 2.0, 3.0);
  const LeeController ctrl(v, LeeParams::scaled_from_paper(v), hover(p0, psi), kT);
  const Vector3d axes[] = {Vector3d::UnitX(), Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d(1, 2, 3).normalized(),
                           Vector3d(-1, 0.5, 2).normalized()};
  for (const Vector3d& a : axes) {
    for (double theta : {0.1, 1.0, 2.0, 3.0}) {
      GIVEN("axis " << a.transpose() << ", angle " << theta << " rad") {
        const LeeTerms o = terms(ctrl, 0.0, at_rest(p0, math::q_z(psi) * math::q_axis(a, theta)));
        LeeController::State st;
        control::ControlOutput out;
        control::Diagnostics diag;
        REQUIRE(ctrl.update(0.0, at_rest(p0, math::q_z(psi) * math::q_axis(a, theta)), st, out, diag));
        THEN("the error function, the error vector and the diagnostic angle match the closed forms") {
          CHECK(o.Psi == Approx(1.0 - std::cos(theta)).margin(1e-14));
          CHECK((o.e_R_B - std::sin(theta) * a).norm() < 1e-14);
          CHECK(diag.attitude_error_deg() == Approx(theta * 180.0 / math::kPi).epsilon(1e-12));
          const Matrix3d R_d = math::rotation(math::q_z(0.4) * math::q_axis(Vector3d(0, 1, 1).normalized(), 0.9));
          const Matrix3d R = R_d * math::rotation(math::q_axis(a, theta));
          CHECK(control::attitude_error_function(R_d, R) == Approx(1.0 - std::cos(theta)).margin(1e-14));
          CHECK((control::attitude_error_vector(R_d, R) - std::sin(theta) * a).norm() < 1e-14);
        }
      }
    }
  }
}

SCENARIO("Lee: the analytic R_d, Ω_d, Ω̇_d are the derivatives along the continuous closed loop", "[lee]") {
  GIVEN("the law inside the ODE right-hand side, off a circle reference with a turning heading") {
    const model::VehicleParams v = sim_vehicle();
    const LeeController ctrl(v, LeeParams::scaled_from_paper(v), circle(), kT);
    const model::QuadrotorPlant plant(v);
    // h = 1e-5: the attitude loop is fast (J ≈ 0.018 kg m², ω_n ≈ 10 rad/s, large Ω̈), so the O(h²) truncation of
    // the central difference of Ȧ is ≈ 4e-4 at h = 1e-4 and 4e-6 at h = 1e-5 (measured: exactly 100×, as h²
    // predicts); round-off stays ≈ 1e-14/h = 1e-9. The 1e-6 relative tolerance then has a 20× margin.
    const double t0 = 0.7, h = 1e-5;
    const control::DesiredSignals d0 = ctrl.reference().evaluate(t0);
    const model::StateVector x0 =
        model::make_state(d0.x + Vector3d(0.1, -0.1, 0.05), d0.v + Vector3d(0.05, 0.1, -0.05),
                          math::q_z(0.5) * math::q_axis(Vector3d(1, 1, 0).normalized(), 0.2), Vector3d(0.2, -0.1, 0.3));
    WHEN("the loop is integrated h forward and h backward") {
      const model::StateVector xp = rk4_closed_loop(ctrl, plant, t0, x0, h);
      const model::StateVector xm = rk4_closed_loop(ctrl, plant, t0, x0, -h);
      const LeeTerms c = terms(ctrl, t0, x0), p = terms(ctrl, t0 + h, xp), m = terms(ctrl, t0 - h, xm);
      auto check = [](const auto& fd, const auto& analytic, const char* name) {
        const double scale = std::max(analytic.norm(), 1.0);
        INFO(name << ": analytic\n" << analytic << "\nFD\n" << fd);
        CHECK((fd - analytic).norm() < 1e-6 * scale);
      };
      THEN("central differences of A, Ȧ, R_d, Ṙ_d, Ω_d match Ȧ, Ä, Ṙ_d, R̈_d, Ω̇_d") {
        check(Vector3d((p.A_W - m.A_W) / (2 * h)), c.A_dot_W, "A_dot");
        check(Vector3d((p.A_dot_W - m.A_dot_W) / (2 * h)), c.A_ddot_W, "A_ddot");
        check(Matrix3d((p.R_d - m.R_d) / (2 * h)), c.R_d_dot, "R_d_dot");
        check(Matrix3d((p.R_d_dot - m.R_d_dot) / (2 * h)), c.R_d_ddot, "R_d_ddot");
        check(Vector3d((p.Omega_d_D - m.Omega_d_D) / (2 * h)), c.Omega_d_dot_D, "Omega_d_dot");
        check(vee_of(c.R_d, (p.R_d - m.R_d) / (2 * h)), c.Omega_d_D, "Omega_d");
        CHECK(c.Omega_d_D.norm() > 0.1);      // the test exercises a moving R_d
        CHECK(c.Omega_d_dot_D.norm() > 0.1);
        CHECK((c.R_d.transpose() * c.R_d - Matrix3d::Identity()).norm() < 1e-14);
        CHECK(c.R_d.determinant() == Approx(1.0).epsilon(1e-14));
      }
    }
  }
}

SCENARIO("Lee: the paper's gains scaled to a vehicle", "[lee]") {
  GIVEN("the paper's own vehicle") {
    model::VehicleParams v = paper_vehicle();
    const LeeParams g = LeeParams::scaled_from_paper(v);
    THEN("the paper's gains come back") {
      CHECK(g.k_x == Approx(16.0 * 4.34).epsilon(1e-15));
      CHECK(g.k_v == Approx(5.6 * 4.34).epsilon(1e-15));
      CHECK(g.k_R == Approx(8.81).epsilon(1e-15));
      CHECK(g.k_Omega == Approx(2.54).epsilon(1e-15));
    }
  }
  GIVEN("the default study's vehicle (m = 1.5 kg, J = diag(0.0181, 0.0181, 0.0362))") {
    const LeeParams g = LeeParams::scaled_from_paper(sim_vehicle());
    const double r = (0.0181 / 0.0820 + 0.0181 / 0.0845 + 0.0362 / 0.1377) / 3.0;  // 0.232607…
    THEN("k_x = 16 m, k_v = 5.6 m (ω_n = 4 rad/s, ζ = 0.7) and k_R, k_Ω scale by the mean inertia ratio") {
      CHECK(g.k_x == Approx(24.0).epsilon(1e-15));
      CHECK(g.k_v == Approx(8.4).epsilon(1e-15));
      CHECK(std::sqrt(g.k_x / 1.5) == Approx(4.0).epsilon(1e-15));
      CHECK(g.k_v / (2.0 * std::sqrt(g.k_x * 1.5)) == Approx(0.7).epsilon(1e-15));
      CHECK(r == Approx(0.232607).epsilon(1e-5));
      CHECK(g.k_R == Approx(8.81 * r).epsilon(1e-15));
      CHECK(g.k_Omega == Approx(2.54 * r).epsilon(1e-15));
    }
  }
}

SCENARIO("Lee: an undefined thrust direction aborts the sample", "[lee]") {
  GIVEN("a vehicle at rest m g / k_x above the hover point (A = −k_x e_x + m g e_z = 0)") {
    const model::VehicleParams v = sim_vehicle();
    const LeeParams g = LeeParams::scaled_from_paper(v);
    const LeeController ctrl(v, g, hover(Vector3d::Zero()), kT);
    const model::StateVector x = at_rest(Vector3d(0, 0, v.mass * v.gravity / g.k_x), math::Quat::Identity());
    WHEN("it is sampled") {
      LeeController::State st;
      st.k = 7;
      control::ControlOutput out;
      out.plant.f_t = -123.0;
      control::Diagnostics diag;
      const bool ok = ctrl.update(0.0, x, st, out, diag);
      THEN("update() fails, leaves the state and the output alone and reports ‖u_d‖") {
        CHECK_FALSE(ok);
        CHECK(st.k == 7);
        CHECK(out.plant.f_t == -123.0);
        CHECK(diag.ud_norm < 1e-9);
      }
    }
  }
  GIVEN("invalid parameters") {
    const model::VehicleParams v = sim_vehicle();
    LeeParams g = LeeParams::scaled_from_paper(v);
    g.k_R = -1.0;
    THEN("the constructor throws") {
      CHECK_THROWS_AS(LeeController(v, g, hover(Vector3d::Zero()), kT), std::invalid_argument);
      CHECK_THROWS_AS(LeeController(v, LeeParams::scaled_from_paper(v), hover(Vector3d::Zero()), 0.0),
                      std::invalid_argument);
    }
  }
}

SCENARIO("Lee: a 30° tilt with a position offset recovers under the sampled loop", "[lee]") {
  GIVEN("the default study's vehicle, 400 Hz zero-order hold, RK4 with 4 sub-steps a period") {
    const model::VehicleParams v = sim_vehicle();
    const LeeController ctrl(v, LeeParams::scaled_from_paper(v), hover(Vector3d::Zero()), kT);
    const model::QuadrotorPlant plant(v);
    model::StateVector x = model::make_state(Vector3d(0.5, -0.3, 0.2), Vector3d(0.2, 0.0, -0.1),
                                             math::q_axis(Vector3d(1, 0.5, 0).normalized(), 30.0 * math::kPi / 180.0),
                                             Vector3d(0.3, -0.2, 0.1));
    LeeController::State st = ctrl.initial_state(x, 0.0);
    const LeeTerms first = terms(ctrl, 0.0, x);
    WHEN("it flies 6 s") {
      double e_x_at_2s = 0.0, psi_at_05s = 0.0;
      bool all_ok = true;
      const int n = static_cast<int>(std::lround(6.0 / kT));
      for (int k = 0; k < n; ++k) {
        const double t = k * kT;
        model::normalize_attitude(x);
        control::ControlOutput out;
        control::Diagnostics diag;
        all_ok = all_ok && ctrl.update(t, x, st, out, diag);
        if (k == static_cast<int>(std::lround(2.0 / kT))) e_x_at_2s = terms(ctrl, t, x).e_x_W.norm();
        if (k == static_cast<int>(std::lround(0.5 / kT))) psi_at_05s = terms(ctrl, t, x).Psi;
        for (int j = 0; j < 4; ++j) x = rk4(plant, x, out.plant, kT / 4);
      }
      model::normalize_attitude(x);
      const LeeTerms last = terms(ctrl, 6.0, x);
      THEN("e_x and Ψ decay (position ω_n = 4 rad/s, ζ = 0.7: e^{−2.8 t})") {
        INFO("Psi(0) = " << first.Psi << ", Psi(0.5) = " << psi_at_05s << ", Psi(6) = " << last.Psi);
        INFO("|e_x|(0) = " << first.e_x_W.norm() << ", (2) = " << e_x_at_2s << ", (6) = " << last.e_x_W.norm());
        CHECK(all_ok);
        CHECK(first.Psi > 0.1);
        CHECK(psi_at_05s < 0.1 * first.Psi);
        CHECK(last.Psi < 1e-10);
        CHECK(e_x_at_2s < 0.2 * first.e_x_W.norm());
        CHECK(last.e_x_W.norm() < 1e-5);
        CHECK(last.e_v_W.norm() < 1e-5);
        CHECK(st.k == n);
      }
    }
  }
}
