// SPEC.md §2: the plant's right-hand side and the mixer, against independent formulas.
#include <catch2/catch.hpp>

#include "quadsim/model/plant.hpp"

using namespace quadsim;
using Eigen::Vector3d;
using Eigen::Vector4d;

namespace {
model::VehicleParams vehicle() {
  model::VehicleParams v;
  v.mass = 1.207;
  v.inertia = Vector3d(0.01267, 0.01239, 0.02359);
  v.gravity = 9.806;
  v.arm_length = 0.225;
  v.thrust_coefficient = 1.031e-5;
  v.torque_coefficient = 1.973e-6;
  v.rotor_inertia = 6e-5;
  return v;
}
}  // namespace

SCENARIO("The mixer M of (11) and its inverse", "[model][mixer]") {
  const model::VehicleParams v = vehicle();
  const model::Mixer mixer(v);
  GIVEN("a commanded wrench") {
    const Vector3d tau(0.03, -0.02, 0.004);
    const double f_t = 13.0;
    WHEN("the inverse mixer's rotor speeds go through M") {
      const Vector4d mu = mixer.wrench(mixer.rotor_speed_sq(tau, f_t));
      THEN("M returns the commanded torque and thrust") {
        CHECK((mu.head<3>() - tau).norm() < 1e-15);
        CHECK(mu[3] == Approx(f_t).epsilon(1e-14));
      }
    }
  }
  GIVEN("the rotor layout of SPEC §2 (+ frame: 1 rear, 2 left, 3 front, 4 right)") {
    const double l = v.arm_length, b = v.thrust_coefficient, k = v.torque_coefficient;
    const Vector3d r[4] = {{-l, 0, 0}, {0, l, 0}, {l, 0, 0}, {0, -l, 0}};
    WHEN("one rotor spins alone") {
      for (int i = 0; i < 4; ++i) {
        Vector4d w2 = Vector4d::Zero();
        w2[i] = 1e5;
        const Vector4d mu = mixer.wrench(w2);
        // Independent physics: thrust F = b Ω² e_z at r_i gives torque r_i × F; the drag reaction of a
        // rotor spinning with angular velocity s_i Ω e_z is −s_i κ Ω² e_z.
        const Vector3d F(0, 0, b * w2[i]);
        const Vector3d expected = r[i].cross(F) - model::kRotorSpin[i] * k * w2[i] * Vector3d::UnitZ();
        THEN("its torque is r × F plus the reaction opposite its spin") {
          CHECK((mu.head<3>() - expected).norm() < 1e-15);
          CHECK(mu[3] == Approx(b * w2[i]));
        }
      }
    }
  }
}

SCENARIO("Plant right-hand side", "[model][plant]") {
  const model::VehicleParams v = vehicle();
  const model::QuadrotorPlant plant(v);
  const math::Quat q = math::quat(0.8, 0.2, -0.4, 0.4).normalized();
  const Vector3d w(0.7, -1.3, 2.1);
  model::StateVector x = model::make_state(Vector3d(1, 2, 3), Vector3d(-0.5, 0.25, 1), q, w);
  model::PlantInput u;
  u.f_t = 11.0;
  u.tau_B = Vector3d(0.01, -0.02, 0.003);
  u.h_r = 0.05;
  model::StateVector xd;
  plant.derivatives(x.data(), u, xd.data());

  THEN("q̇ equals ½ Ξ(q) ω (matrix form, independent of the Hamilton product)") {
    Eigen::Matrix<double, 4, 3> Xi;
    Xi << -q.x(), -q.y(), -q.z(), q.w(), -q.z(), q.y(), q.z(), q.w(), -q.x(), -q.y(), q.x(), q.w();
    const Vector4d qdot = 0.5 * Xi * w;
    CHECK((xd.segment<4>(model::StateIndex::kQuaternion) - qdot).norm() < 1e-15);
  }
  THEN("Ṙ = R [ω]× by a finite difference of R(q(t))") {
    const double h = 1e-6;
    model::StateVector xp = x, xm = x;
    xp.segment<4>(6) += h * xd.segment<4>(6);
    xm.segment<4>(6) -= h * xd.segment<4>(6);
    const Eigen::Matrix3d Rdot_fd =
        (math::rotation(model::attitude_WB(xp)) - math::rotation(model::attitude_WB(xm))) / (2 * h);
    CHECK((Rdot_fd - math::rotation(q) * math::skew(w)).norm() < 1e-8);
  }
  THEN("v̇ = (f_t/m) R e_z − g e_z and ẋ = v") {
    const Vector3d a = u.f_t / v.mass * (q.toRotationMatrix() * Vector3d::UnitZ()) - v.gravity * Vector3d::UnitZ();
    CHECK((model::velocity_W(xd) - a).norm() < 1e-14);
    CHECK((model::position_W(xd) - model::velocity_W(x)).norm() == 0.0);
  }
  THEN("d/dt of the body angular momentum I ω + h_r e_z equals τ − ω × (I ω + h_r e_z) (Euler with rotors)") {
    const Vector3d I = v.inertia;
    const Vector3d H = I.cwiseProduct(w) + Vector3d(0, 0, u.h_r);
    const Vector3d Hdot = I.cwiseProduct(model::body_rate_B(xd));  // h_r is held constant
    CHECK((Hdot - (u.tau_B - w.cross(H))).norm() < 1e-15);
  }
  THEN("the gyroscopic torque has the sign of ω × h_r: spinning CCW rotors resist a roll rate by pitching") {
    model::StateVector x1 = model::make_state(Vector3d::Zero(), Vector3d::Zero(), math::Quat::Identity(),
                                              Vector3d(1, 0, 0));
    model::PlantInput u1;
    u1.h_r = 0.01;  // net CCW rotor momentum (+z_B)
    model::StateVector d1;
    plant.derivatives(x1.data(), u1, d1.data());
    // G_a = ω × h e_z = (1,0,0) × (0,0,h) = (0,−h,0), and I ω̇ = −G_a ⇒ ω̇_y = +h / I_yy.
    CHECK(d1[model::StateIndex::kBodyRate + 1] == Approx(u1.h_r / v.inertia.y()));
    CHECK(d1[model::StateIndex::kBodyRate] == 0.0);
  }
  THEN("the rotor momentum follows the spin signs: rotors 2, 4 spin CCW (+z)") {
    CHECK(model::rotor_momentum(v, Vector4d(0, 100, 0, 0)) == Approx(v.rotor_inertia * 100));
    CHECK(model::rotor_momentum(v, Vector4d(100, 0, 0, 0)) == Approx(-v.rotor_inertia * 100));
  }
}

SCENARIO("The analytic Jacobian of the plant matches central differences", "[model][plant][jacobian]") {
  const model::VehicleParams v = vehicle();
  const model::QuadrotorPlant plant(v);
  constexpr int n = model::kStateSize;
  for (unsigned seed : {1u, 2u, 3u}) {
    GIVEN("a random state (non-unit quaternion of either sign) and input with rotor momentum, seed " << seed) {
      srand(seed);
      model::StateVector x = model::StateVector::Random() * 2.0;
      if (seed == 2) x.segment<4>(model::StateIndex::kQuaternion) *= -1.0;
      model::PlantInput u;
      u.f_t = 8.0 + seed;
      u.tau_B = Vector3d(0.02, -0.01, 0.004) * seed;
      u.h_r = 0.03 * seed;
      double J[n * n];
      plant.jacobian(x.data(), u, J);
      THEN("every entry agrees with a central difference of derivatives()") {
        const double h = 1e-6;
        double worst = 0.0;
        for (int j = 0; j < n; ++j) {
          model::StateVector xp = x, xm = x, fp, fm;
          xp[j] += h;
          xm[j] -= h;
          plant.derivatives(xp.data(), u, fp.data());
          plant.derivatives(xm.data(), u, fm.data());
          for (int i = 0; i < n; ++i) {
            const double fd = (fp[i] - fm[i]) / (2 * h);
            worst = std::max(worst, std::abs(J[i + n * j] - fd) / (1.0 + std::abs(fd)));
          }
        }
        // f is at most quadratic in x: the central difference is exact up to rounding (~1e-10 here).
        CHECK(worst < 1e-8);
      }
    }
  }
}
