// PX4 PositionControl in z-up (control/px4/position_control.hpp): small-signal gains by finite
// differences against PX4's formulas, the D and I terms, and every limiting branch.
#include <catch2/catch.hpp>

#include "../support/test_configs.hpp"
#include <algorithm>
#include <cmath>

#include "quadsim/control/px4/position_control.hpp"
#include "quadsim/control/px4/px4_controller.hpp"

using namespace quadsim;
using namespace quadsim::control::px4;
using Eigen::Vector3d;

namespace {

constexpr double kT = 1.0 / 400.0;
constexpr double kG = 9.806;

model::VehicleParams vehicle() { return testing::sim_vehicle(); }

PositionControlParams defaults() { return control::Px4Params::defaults_for(vehicle()).position; }

/// One sample from a fresh memory (no integral, no derivative) at (x, v).
PositionControlOutput sample(const PositionControl& pc, const PositionSetpoint& sp, const Vector3d& x, const Vector3d& v) {
  PositionControlState s = pc.initial_state(v);
  PositionControlOutput out;
  pc.update(sp, x, v, s, out);
  return out;
}

double tilt_deg(const Vector3d& u) { return std::acos(u.normalized().z()) * 180.0 / 3.14159265358979323846; }

}  // namespace

SCENARIO("PX4 position loop: small-signal gains match PX4's cascade formulas", "[px4][position]") {
  GIVEN("PX4's default gains and the vehicle at rest on its setpoint") {
    const PositionControlParams p = defaults();
    const PositionControl pc(p, kT);
    const PositionSetpoint sp{};
    const double h = 1e-3;
    WHEN("the position is perturbed (central differences)") {
      THEN("∂a_sp/∂x = −P_pos·P_vel per axis (MPC_XY_P·MPC_XY_VEL_P_ACC, MPC_Z_P·MPC_Z_VEL_P_ACC)") {
        for (int i = 0; i < 3; ++i) {
          const Vector3d dx = h * Vector3d::Unit(i);
          const Vector3d da = sample(pc, sp, dx, Vector3d::Zero()).a_sp_W - sample(pc, sp, -dx, Vector3d::Zero()).a_sp_W;
          CHECK(da[i] / (2 * h) == Approx(-p.pos_p[i] * p.vel_p[i]).epsilon(1e-9));
          CHECK(da.norm() == Approx(std::abs(da[i])).epsilon(1e-12));  // no cross-coupling
        }
        CHECK(p.pos_p.x() * p.vel_p.x() == Approx(0.95 * 1.8));
        CHECK(p.pos_p.z() * p.vel_p.z() == Approx(1.0 * 4.0));
      }
      THEN("near hover the thrust vector follows: ∂u_x/∂x = −P_pos·P_vel and ∂u_z/∂z = −P_pos·P_vel") {
        const Vector3d dx = h * Vector3d::UnitX(), dz = h * Vector3d::UnitZ();
        const double dux = (sample(pc, sp, dx, Vector3d::Zero()).u_W - sample(pc, sp, -dx, Vector3d::Zero()).u_W).x();
        const double duz = (sample(pc, sp, dz, Vector3d::Zero()).u_W - sample(pc, sp, -dz, Vector3d::Zero()).u_W).z();
        CHECK(dux / (2 * h) == Approx(-0.95 * 1.8).epsilon(1e-6));
        CHECK(duz / (2 * h) == Approx(-4.0).epsilon(1e-9));
      }
    }
    WHEN("the velocity is perturbed with no derivative kick") {
      THEN("∂a_sp/∂v = −P_vel per axis") {
        for (int i = 0; i < 3; ++i) {
          const Vector3d dv = h * Vector3d::Unit(i);
          const double da = (sample(pc, sp, Vector3d::Zero(), dv).a_sp_W - sample(pc, sp, Vector3d::Zero(), -dv).a_sp_W)[i];
          CHECK(da / (2 * h) == Approx(-p.vel_p[i]).epsilon(1e-9));
        }
      }
    }
    WHEN("the velocity changes by δ between two samples") {
      PositionControlState s = pc.initial_state(Vector3d::Zero());
      PositionControlOutput out;
      const double d = 0.01;
      pc.update(sp, Vector3d::Zero(), Vector3d(d, 0, 0), s, out);
      THEN("D acts on the BlockDerivative of the measured velocity (low-pass MPC_VELD_LP = 5 Hz)") {
        const double b = 2 * 3.14159265358979323846 * 5.0 * kT, alpha = b / (1 + b);
        CHECK(out.accel_W.x() == Approx(alpha * d / kT).epsilon(1e-12));
        CHECK(out.a_sp_W.x() == Approx(-1.8 * d - 0.2 * alpha * d / kT).epsilon(1e-12));
      }
    }
    WHEN("a horizontal velocity error is held for N samples") {
      PositionControlState s = pc.initial_state(Vector3d(-0.1, 0.05, 0));
      PositionControlOutput out;
      const int n = 200;
      for (int k = 0; k < n; ++k) pc.update(sp, Vector3d::Zero(), Vector3d(-0.1, 0.05, 0), s, out);
      THEN("the integral grows by e·I·dt per sample (MPC_XY_VEL_I_ACC), and enters a_sp") {
        CHECK(s.vel_int_W.x() == Approx(n * 0.1 * 0.4 * kT).epsilon(1e-12));
        CHECK(s.vel_int_W.y() == Approx(-n * 0.05 * 0.4 * kT).epsilon(1e-12));
        CHECK(s.vel_int_W.z() == 0.0);
        CHECK(out.a_sp_W.x() == Approx(1.8 * 0.1 + (n - 1) * 0.1 * 0.4 * kT).epsilon(1e-12));
      }
    }
  }
}

SCENARIO("PX4 position loop: the acceleration → thrust map of _accelerationControl", "[px4][position]") {
  GIVEN("an acceleration feed-forward a (within the tilt limit)") {
    const PositionControl pc(defaults(), kT);
    PositionSetpoint sp;
    sp.a_W = Vector3d(1.2, -0.7, 0.8);
    const PositionControlOutput out = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
    THEN("the direction is (a_x, a_y, g) and the vertical part g + a_z (MPC_ACC_DECOUPLE): u_xy = a_xy (g + a_z)/g") {
      CHECK(out.u_W.z() == Approx(kG + 0.8).epsilon(1e-12));
      CHECK(out.u_W.x() == Approx(1.2 * (kG + 0.8) / kG).epsilon(1e-12));
      CHECK(out.u_W.y() == Approx(-0.7 * (kG + 0.8) / kG).epsilon(1e-12));
      CHECK_FALSE(out.tilt_limited);
      CHECK_FALSE(out.thrust_min_limited);
    }
  }
}

SCENARIO("PX4 position loop: the saturation branches", "[px4][position]") {
  const PositionControlParams p = defaults();
  const PositionControl pc(p, kT);
  GIVEN("a far position setpoint") {
    PositionSetpoint sp;
    WHEN("it is 100 m away horizontally") {
      sp.x_W = Vector3d(100, 0, 0);
      const PositionControlOutput out = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
      THEN("the velocity setpoint is cut to MPC_XY_VEL_MAX") {
        CHECK(out.vel_xy_limited);
        CHECK(out.v_sp_W.x() == Approx(12.0));
      }
    }
    WHEN("it is 100 m above or below") {
      sp.x_W = Vector3d(0, 0, 100);
      const PositionControlOutput up = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
      sp.x_W = Vector3d(0, 0, -100);
      const PositionControlOutput down = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
      THEN("v_sp,z is cut to +MPC_Z_VEL_MAX_UP and −MPC_Z_VEL_MAX_DN (z up)") {
        CHECK(up.vel_z_limited);
        CHECK(up.v_sp_W.z() == Approx(3.0));
        CHECK(down.vel_z_limited);
        CHECK(down.v_sp_W.z() == Approx(-1.5));
      }
    }
    WHEN("the P part asks 5 m/s along x and the feed-forward 15 m/s along y") {
      sp.x_W = Vector3d(5.0 / 0.95, 0, 0);
      sp.v_W = Vector3d(0, 15, 0);
      const PositionControlOutput out = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
      THEN("constrainXY keeps the P part whole and shortens the feed-forward") {
        CHECK(out.v_sp_W.x() == Approx(5.0).epsilon(1e-12));
        CHECK(out.v_sp_W.y() == Approx(std::sqrt(144.0 - 25.0)).epsilon(1e-12));
      }
    }
  }
  GIVEN("a large horizontal acceleration demand (20 m/s²)") {
    PositionSetpoint sp;
    sp.a_W = Vector3d(20, 0, 0);
    const PositionControlOutput out = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
    THEN("the thrust tilt is limited to MPC_TILTMAX_AIR and the vertical part still holds g") {
      CHECK(out.tilt_limited);
      CHECK(tilt_deg(out.u_W) == Approx(45.0).epsilon(1e-9));
      CHECK(out.u_W.z() == Approx(kG).epsilon(1e-12));
    }
  }
  GIVEN("a vehicle falling at 0.5 m/s for long") {
    PositionControlState s = pc.initial_state(Vector3d(0, 0, -0.5));
    PositionControlOutput out;
    for (int k = 0; k < 5000; ++k) pc.update({}, Vector3d::Zero(), Vector3d(0, 0, -0.5), s, out);
    THEN("the vertical integral is clamped to g") {
      CHECK(out.int_z_clamped);
      CHECK(s.vel_int_W.z() == Approx(kG));
      CHECK_FALSE(out.thrust_z_limited);
    }
  }
  GIVEN("a vehicle falling at 10 m/s (vertical thrust beyond MPC_THR_MAX)") {
    PositionControlState s = pc.initial_state(Vector3d(0, 0, -10));
    PositionControlOutput out;
    pc.update({}, Vector3d::Zero(), Vector3d(0, 0, -10), s, out);
    THEN("u_z is cut to u_max and the vertical integral does not wind up") {
      CHECK(out.thrust_z_limited);
      CHECK(out.u_W.z() == Approx(p.thrust_max));
      CHECK(s.vel_int_W.z() == 0.0);
    }
  }
  GIVEN("a low thrust ceiling (u_max = 12 m/s², no margin) and 9 m/s² horizontal demand") {
    PositionControlParams q = p;
    q.thrust_max = 12.0;
    q.thrust_xy_margin = 0.0;
    const PositionControl pc12(q, kT);
    PositionSetpoint sp;
    sp.a_W = Vector3d(9, 0, 0);
    PositionControlState s = pc12.initial_state(Vector3d(-0.1, 0, 0));
    PositionControlOutput out;
    pc12.update(sp, Vector3d::Zero(), Vector3d(-0.1, 0, 0), s, out);
    THEN("vertical has priority, the horizontal thrust takes what is left, and the integral unwinds (ARW 2/P)") {
      CHECK(out.thrust_xy_limited);
      CHECK(out.u_W.z() == Approx(kG).epsilon(1e-12));
      CHECK(out.u_W.x() == Approx(std::sqrt(144.0 - kG * kG)).epsilon(1e-12));
      CHECK(out.u_W.norm() == Approx(12.0).epsilon(1e-12));
      const double e_eff = 0.1 - 2.0 / 1.8 * (out.a_sp_W.x() - out.u_W.x());
      CHECK(e_eff < 0.0);
      CHECK(s.vel_int_W.x() == Approx(e_eff * 0.4 * kT).epsilon(1e-12));
    }
  }
  GIVEN("a free-fall acceleration setpoint a = −g e_z (the thrust vector would vanish)") {
    PositionSetpoint sp;
    sp.a_W = Vector3d(0, 0, -kG);
    const PositionControlOutput out = sample(pc, sp, Vector3d::Zero(), Vector3d::Zero());
    THEN("PX4 keeps MPC_THR_MIN along the planned (level) direction") {
      CHECK(out.thrust_min_limited);
      CHECK(out.u_W.allFinite());
      CHECK(out.u_W.z() == Approx(p.thrust_min));
      CHECK(out.u_W.head<2>().norm() == 0.0);
    }
    AND_WHEN("MPC_THR_MIN is 0") {
      PositionControlParams q = p;
      q.thrust_min = 0.0;
      const PositionControlOutput o0 = sample(PositionControl(q, kT), sp, Vector3d::Zero(), Vector3d::Zero());
      THEN("setThrustLimits' floor (1e-3 of full thrust) still leaves a direction") {
        CHECK(o0.thrust_min_limited);
        CHECK(o0.u_W.z() == Approx(1e-3 * q.thrust_max));
      }
    }
  }
}

namespace {

/// PX4's _accelerationControl and thrust limits as PX4 writes them (acos in limitTilt, square roots in
/// the vertical-priority limits): the independent reference for the squared-norm form in update().
Vector3d thrust_reference(const PositionControlParams& p, const Vector3d& a_sp) {
  const double g = p.gravity;
  Vector3d dir = Vector3d(a_sp.x(), a_sp.y(), g).normalized();
  const double dot = std::clamp(dir.z(), -1.0, 1.0);
  if (std::acos(dot) > p.tilt_max) {
    Vector3d rej = dir - dot * Vector3d::UnitZ();
    dir = std::cos(p.tilt_max) * Vector3d::UnitZ() + std::sin(p.tilt_max) * rej.normalized();
  }
  const double u_min = std::max(p.thrust_min, 1e-3 * p.thrust_max);
  double collective = (a_sp.z() + g) / dir.z();
  if (collective < u_min) collective = u_min;
  Vector3d u = dir * collective;
  const double u_xy_norm = u.head<2>().norm();
  const double allocated = std::min(u_xy_norm, p.thrust_xy_margin);
  const double u_z_max = std::sqrt(std::max(p.thrust_max * p.thrust_max - allocated * allocated, 0.0));
  if (u.z() > u_z_max) u.z() = u_z_max;
  const double rem = p.thrust_max * p.thrust_max - u.z() * u.z();
  const double u_xy_max = rem > 0.0 ? std::sqrt(rem) : 0.0;
  if (u_xy_norm > u_xy_max) u.head<2>() *= u_xy_max / u_xy_norm;
  return u;
}

}  // namespace

SCENARIO("PX4 position loop: the thrust limits agree with PX4's acos / square-root form", "[px4][position]") {
  GIVEN("acceleration setpoints across every branch (tilt, minimum, vertical and horizontal limits)") {
    PositionControlParams p = defaults();
    const PositionControl pc(p, kT);
    PositionControlParams q = p;  // a low ceiling and a margin, so both thrust limits act
    q.thrust_max = 12.0;
    q.thrust_xy_margin = 3.0;
    const PositionControl pc12(q, kT);
    int tilt = 0, zlim = 0, xylim = 0, minlim = 0;
    for (int i = 0; i < 2000; ++i) {
      const double s = 0.01 * i;
      const Vector3d a(30.0 * std::sin(1.3 * s), 25.0 * std::cos(0.7 * s + 0.4), 40.0 * std::sin(0.37 * s) - 5.0);
      PositionSetpoint sp;
      sp.a_W = a;
      for (const auto* c : {&pc, &pc12}) {
        const PositionControlOutput out = sample(*c, sp, Vector3d::Zero(), Vector3d::Zero());
        const Vector3d ref = thrust_reference(c->params(), out.a_sp_W);
        CHECK((out.u_W - ref).norm() <= 1e-12 * (1.0 + ref.norm()));
        tilt += out.tilt_limited;
        zlim += out.thrust_z_limited;
        xylim += out.thrust_xy_limited;
        minlim += out.thrust_min_limited;
      }
    }
    THEN("every limiting branch was exercised") {
      CHECK(tilt > 100);
      CHECK(zlim > 100);
      CHECK(xylim > 100);
      CHECK(minlim > 100);
    }
  }
}

SCENARIO("PX4 limitTilt: the precomputed-cosine test equals the acos test", "[px4][position]") {
  GIVEN("unit vectors at angles around each limit, and limits in [0, π) and outside") {
    for (const double theta : {0.0, 0.3, 0.7853981633974483, 1.2, 3.0, 3.5, -0.2}) {
      const TiltLimit lim(theta);
      for (int i = 0; i <= 400; ++i) {
        const double ang = -0.1 + 3.3 * i / 400.0 + 1e-3;  // polar angle of the body vector
        const double az = 0.37 * i;
        Vector3d b1(std::sin(ang) * std::cos(az), std::sin(ang) * std::sin(az), std::cos(ang));
        Vector3d b2 = b1;
        const bool r1 = limit_tilt(b1, Vector3d::UnitZ(), theta);
        const bool r2 = limit_tilt(b2, Vector3d::UnitZ(), lim);
        CHECK(r1 == r2);
        CHECK((b1 - b2).norm() < 1e-15);
      }
    }
  }
}
