// The PX4-style cascade (control/px4/px4_controller.hpp): hover equilibrium, the vehicle scaling of the
// gains (torque scale and the resulting rate bandwidth), the vanishing-thrust guard, and a closed-loop
// recovery from a 30° tilt integrated with RK4 at 400 Hz under a zero-order hold.
#include <catch2/catch.hpp>

#include "../support/test_configs.hpp"
#include <cmath>
#include <type_traits>

#include "quadsim/control/px4/px4_controller.hpp"
#include "quadsim/model/plant.hpp"

using namespace quadsim;
using control::Px4Controller;
using control::Px4Params;
using Eigen::Vector3d;

namespace {

constexpr double kT = 1.0 / 400.0;
constexpr double kG = 9.806;
constexpr double kPi = 3.14159265358979323846;

model::VehicleParams vehicle() { return testing::sim_vehicle(); }

control::Reference hover_at(const Vector3d& x, double psi = 0.0) {
  return control::Reference(control::HoverReference{x}, control::HeadingReference{psi, 0.0});
}

/// Fixed-step RK4 of the plant over one hold period with `n` substeps (input held).
void rk4_period(const model::QuadrotorPlant& plant, model::StateVector& x, const model::PlantInput& u, int n) {
  const double h = kT / n;
  model::StateVector k1, k2, k3, k4, y;
  for (int i = 0; i < n; ++i) {
    plant.derivatives(x.data(), u, k1.data());
    y = x + 0.5 * h * k1;
    plant.derivatives(y.data(), u, k2.data());
    y = x + 0.5 * h * k2;
    plant.derivatives(y.data(), u, k3.data());
    y = x + h * k3;
    plant.derivatives(y.data(), u, k4.data());
    x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  model::normalize_attitude(x);
}

}  // namespace

SCENARIO("PX4 cascade: hover equilibrium", "[px4][controller]") {
  GIVEN("the vehicle level at rest on a hover setpoint") {
    const model::VehicleParams v = vehicle();
    const Px4Controller c(v, Px4Params::defaults_for(v), hover_at(Vector3d(1, -2, 3)), kT);
    const model::StateVector x =
        model::make_state(Vector3d(1, -2, 3), Vector3d::Zero(), math::Quat::Identity(), Vector3d::Zero());
    Px4Controller::State s = c.initial_state(x, 0.0);
    control::ControlOutput out;
    control::Diagnostics d;
    WHEN("it samples") {
      const bool ok = c.update(0.0, x, s, out, d);
      THEN("f = m g, τ = 0 and every rotor turns at sqrt(m g / 4b)") {
        CHECK(ok);
        CHECK(out.plant.f_t == Approx(v.mass * kG).epsilon(1e-12));
        CHECK(out.plant.tau_B.norm() < 1e-12);
        for (int i = 0; i < 4; ++i) CHECK(out.rotor_speed[i] == Approx(v.hover_rotor_speed()).epsilon(1e-12));
        CHECK(d.ud_norm == Approx(kG).epsilon(1e-12));
        CHECK((d.u_d_W - Vector3d(0, 0, kG)).norm() < 1e-12);
        CHECK(math::rotation_angle(d.attitude_error) < 1e-12);
        CHECK(d.rate_error == 0.0);
        CHECK(std::is_same_v<Px4Controller::DiagnosticsType, control::Diagnostics>);  // the generic ones only
        CHECK(std::isnan(control::law_columns(d).attitude_error_wxyz[0]));
        CHECK(s.k == 1);
      }
      AND_THEN("a copy of the controller gives the same command (it owns its vehicle and mixer)") {
        const Px4Controller copy = c;
        Px4Controller::State s2 = copy.initial_state(x, 0.0);
        control::ControlOutput out2;
        copy.update(0.0, x, s2, out2, d);
        CHECK(out2.plant.f_t == out.plant.f_t);
        CHECK((out2.rotor_speed - out.rotor_speed).norm() == 0.0);
      }
    }
  }
}

SCENARIO("PX4 cascade: defaults scaled to the vehicle", "[px4][controller]") {
  GIVEN("the default vehicle (f_max = 4 b Ω_max²)") {
    const model::VehicleParams v = vehicle();
    const Px4Params p = Px4Params::defaults_for(v);
    const double f_max = 4 * v.thrust_coefficient * v.max_rotor_speed * v.max_rotor_speed;
    THEN("thrust fractions become specific thrusts and the unit torques are the allocator's") {
      CHECK(p.position.thrust_max == Approx(f_max / v.mass));
      CHECK(p.position.thrust_min == Approx(0.12 * f_max / v.mass));
      CHECK(p.position.thrust_xy_margin == Approx(0.3 * f_max / v.mass));
      CHECK(p.torque_scale_B.x() == Approx(2 * v.arm_length * f_max / 4));
      CHECK(p.torque_scale_B.y() == Approx(2 * v.arm_length * f_max / 4));
      CHECK(p.torque_scale_B.z() == Approx(4 * v.torque_coefficient * v.max_rotor_speed * v.max_rotor_speed));
    }
    THEN("a unit normalised roll torque is a ±Ω_max² differential on rotors 2 and 4 about hover") {
      const model::Mixer m(v);
      const Eigen::Vector4d d = m.rotor_speed_sq(Vector3d(p.torque_scale_B.x(), 0, 0), 0.0);
      CHECK(d[1] == Approx(v.max_rotor_speed * v.max_rotor_speed));
      CHECK(d[3] == Approx(-v.max_rotor_speed * v.max_rotor_speed));
      CHECK(std::abs(d[0]) + std::abs(d[2]) < 1e-6);
    }
  }
  GIVEN("a vehicle without a rotor-speed limit") {
    model::VehicleParams v = vehicle();
    v.max_rotor_speed = 0.0;
    const Px4Params p = Px4Params::defaults_for(v);
    THEN("the maximum thrust is 2 m g (MPC_THR_HOVER = 0.5)") { CHECK(p.position.thrust_max == Approx(2 * kG)); }
  }
  GIVEN("invalid parameters") {
    const model::VehicleParams v = vehicle();
    Px4Params p = Px4Params::defaults_for(v);
    p.attitude.yaw_weight = 1.5;
    THEN("construction throws") { CHECK_THROWS_AS(Px4Controller(v, p, hover_at(Vector3d::Zero()), kT), std::invalid_argument); }
  }
}

SCENARIO("PX4 cascade: the collective thrust is ‖u‖, not re-projected on the current body z", "[px4][controller]") {
  GIVEN("a vehicle on its hover setpoint but rolled 20°") {
    const model::VehicleParams v = vehicle();
    const Px4Controller c(v, Px4Params::defaults_for(v), hover_at(Vector3d::Zero()), kT);
    const model::StateVector x = model::make_state(Vector3d::Zero(), Vector3d::Zero(),
                                                   math::q_axis(Vector3d::UnitX(), 20 * kPi / 180), Vector3d::Zero());
    Px4Controller::State s = c.initial_state(x, 0.0);
    control::ControlOutput out;
    control::Diagnostics d;
    c.update(0.0, x, s, out, d);
    THEN("f = m g (PX4: thrust_body = −‖thr_sp‖, the vertical demand projected on the planned attitude)") {
      CHECK(out.plant.f_t == Approx(v.mass * kG).epsilon(1e-12));
      CHECK(math::rotation_angle(d.attitude_error) == Approx(20 * kPi / 180).epsilon(1e-12));
      CHECK(out.plant.tau_B.x() < 0.0);  // rolls back towards level
    }
  }
}

SCENARIO("PX4 cascade: small-signal rate bandwidth on the vehicle", "[px4][controller]") {
  GIVEN("the roll-rate loop (RateControl, torque scale, J_x) under a 400 Hz hold, and a 0.1 rad/s step") {
    const model::VehicleParams v = vehicle();
    const Px4Params p = Px4Params::defaults_for(v);
    const control::px4::RateControl rc(p.rate, kT);
    control::px4::RateControlState s = rc.initial_state(Vector3d::Zero());
    const double a = p.torque_scale_B.x() / v.inertia.x();  // ω̇ per unit normalised torque [rad/s²]
    const double step = 0.1;
    double w = 0.0, first_accel = 0.0, t63 = -1.0, peak = 0.0;
    for (int k = 0; k < 800; ++k) {
      const Vector3d c = rc.update(Vector3d(w, 0, 0), Vector3d(step, 0, 0), s);
      const double w_dot = a * c.x();  // rigid body about x, exact over the hold
      if (k == 0) first_accel = w_dot;
      w += kT * w_dot;
      peak = std::max(peak, w);
      if (t63 < 0 && w >= 0.632 * step) t63 = (k + 1) * kT;
    }
    THEN("the initial angular acceleration is P·τ_scale/J·Δω (≈ 60 1/s: PX4's gain on this airframe)") {
      CHECK(first_accel == Approx(0.15 * a * step).epsilon(1e-12));
      CHECK(0.15 * a == Approx(60.1).epsilon(0.01));
    }
    THEN("the response is stable, settles, and its rise time matches P/(1 + D·a) within 25 %") {
      const double tau = (1.0 + 0.003 * a) / (0.15 * a);  // continuous model with D as virtual inertia
      CHECK(t63 > 0.75 * tau);
      CHECK(t63 < 1.25 * tau);
      CHECK(peak < 1.2 * step);
      CHECK(w == Approx(step).epsilon(0.03));
    }
  }
}

SCENARIO("PX4 cascade: the vanishing thrust vector is guarded, not aborted", "[px4][controller]") {
  GIVEN("a level vehicle on its position setpoint climbing at g/4, so that a_sp = −g e_z") {
    const model::VehicleParams v = vehicle();
    const Px4Params p = Px4Params::defaults_for(v);
    const Px4Controller c(v, p, hover_at(Vector3d::Zero(), 0.2), kT);
    const model::StateVector x =
        model::make_state(Vector3d::Zero(), Vector3d(0, 0, kG / 4.0), math::Quat::Identity(), Vector3d::Zero());
    Px4Controller::State s = c.initial_state(x, 0.0);
    control::px4::PositionControlOutput probe;
    {
      Px4Controller::State s0 = s;
      control::Px4Terms terms;
      c.compute(0.0, x, s0, terms);
      probe = terms.position;
    }
    control::ControlOutput out;
    control::Diagnostics d;
    const bool ok = c.update(0.0, x, s, out, d);
    THEN("PX4's minimum-thrust branch is taken: u = MPC_THR_MIN level, finite outputs, update succeeds") {
      CHECK(probe.a_sp_W.z() == Approx(-kG).epsilon(1e-12));
      CHECK(probe.thrust_min_limited);
      CHECK(ok);
      CHECK(out.plant.f_t == Approx(v.mass * p.position.thrust_min).epsilon(1e-12));
      CHECK(d.ud_norm == Approx(p.position.thrust_min).epsilon(1e-12));
      CHECK(out.plant.tau_B.allFinite());
      CHECK(out.rotor_speed.allFinite());
      CHECK(math::to_wxyz(d.attitude_error).allFinite());
      CHECK(math::rotation_angle(d.attitude_error) == Approx(0.2).epsilon(1e-9));  // only the heading error
    }
  }
}

SCENARIO("PX4 cascade: closed-loop recovery from a 30° tilt (RK4, 400 Hz hold)", "[px4][controller][flight]") {
  for (control::Actuator act : {control::Actuator::Ideal, control::Actuator::Saturated}) {
    GIVEN(std::string("a hover setpoint, the vehicle there but tilted 30°, actuator ") +
          (act == control::Actuator::Ideal ? "ideal" : "saturated")) {
      const model::VehicleParams v = vehicle();
      Px4Params p = Px4Params::defaults_for(v);
      p.actuator = act;
      const Vector3d x_r(0.5, -0.3, 2.0);
      const Px4Controller c(v, p, hover_at(x_r, 0.4), kT);
      const model::QuadrotorPlant plant(v);
      model::StateVector x = model::make_state(x_r, Vector3d::Zero(),
                                               math::q_axis(Vector3d(1, 1, 0).normalized(), 30 * kPi / 180) * math::q_z(0.4),
                                               Vector3d::Zero());
      Px4Controller::State s = c.initial_state(x, 0.0);
      control::ControlOutput out;
      control::Diagnostics d;
      double tilt_at_05 = 0, att_err_at_05 = 0, max_pos_err = 0;
      const int n = 8000;  // 20 s: the slowest PX4 mode (xy velocity integrator) has τ ≈ 4.7 s
      for (int k = 0; k < n; ++k) {
        const double t = k * kT;
        REQUIRE(c.update(t, x, s, out, d));
        REQUIRE(out.plant.tau_B.allFinite());
        if (k == 200) {  // after the first sample at 0.5 s: d describes x at t = 0.5 s
          tilt_at_05 = math::tilt_angle(model::attitude_WB(x)) * 180 / kPi;
          att_err_at_05 = d.attitude_error_deg();
        }
        max_pos_err = std::max(max_pos_err, (model::position_W(x) - x_r).norm());
        rk4_period(plant, x, out.plant, 4);
      }
      THEN("the attitude loops converge within 0.5 s, the excursion stays small and the vehicle returns") {
        CHECK(att_err_at_05 < 2.0);   // against the setpoint (inner loops)
        CHECK(tilt_at_05 < 10.0);     // what is left is the position loop braking the drift
        CHECK(max_pos_err < 0.5);
        CHECK((model::position_W(x) - x_r).norm() < 0.005);
        CHECK(model::velocity_W(x).norm() < 0.005);
        CHECK(math::tilt_angle(model::attitude_WB(x)) * 180 / kPi < 0.05);
        CHECK(d.attitude_error_deg() < 0.05);
        CHECK(std::abs(math::wrap(math::heading(model::attitude_WB(x)) - 0.4)) < 0.01);
      }
    }
  }
}
