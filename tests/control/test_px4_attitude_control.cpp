// PX4 AttitudeControl::update (tilt-prioritised quaternion P, Brescianini, Hehn & D'Andrea 2013) and
// ControlMath::bodyzToAttitude in quadsim's z-up frames (control/px4/attitude_control.hpp).
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <random>

#include "quadsim/control/px4/attitude_control.hpp"

using namespace quadsim;
using namespace quadsim::control::px4;
using Eigen::Vector3d;
using math::Quat;

namespace {

constexpr double kPi = 3.14159265358979323846;

Quat random_attitude(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return math::normalized(math::quat(n(rng), n(rng), n(rng), n(rng)));
}

Quat neg(const Quat& q) { return math::quat(-q.w(), -q.x(), -q.y(), -q.z()); }

/// No rate limit, so the P law itself is visible.
AttitudeControlParams unlimited(double yaw_weight = 0.4) {
  AttitudeControlParams p;
  p.yaw_weight = yaw_weight;
  p.rate_max = Vector3d::Constant(1e9);
  return p;
}

}  // namespace

SCENARIO("PX4 attitude P: q and −q are the same attitude", "[px4][attitude]") {
  GIVEN("random attitudes and setpoints") {
    std::mt19937 rng(7);
    const AttitudeControl ac(unlimited());
    for (int i = 0; i < 50; ++i) {
      const Quat q = random_attitude(rng), qd = random_attitude(rng);
      const Vector3d w = ac.update(q, qd, 0.3);
      THEN("the rate setpoint does not depend on the sign of q or of q_sp") {
        CHECK((ac.update(neg(q), qd, 0.3) - w).norm() < 1e-12);
        CHECK((ac.update(q, neg(qd), 0.3) - w).norm() < 1e-12);
        CHECK((ac.update(neg(q), neg(qd), 0.3) - w).norm() < 1e-12);
      }
    }
  }
}

SCENARIO("PX4 attitude P: a pure tilt error", "[px4][attitude]") {
  GIVEN("a yawed vehicle and a setpoint tilted from it by θ about a horizontal W axis a") {
    const AttitudeControl ac(unlimited());
    const Quat q = math::q_z(0.7);
    const Vector3d a_W(std::cos(0.3), std::sin(0.3), 0.0);
    const double theta = 0.4;
    const Quat qd = math::q_axis(a_W, theta) * q;
    AttitudeControlTerms terms;
    const Vector3d w = ac.update(q, qd, 0.0, &terms);
    THEN("ω_sp = 2 sin(θ/2) K ⊙ (R^T a): towards the setpoint, in body axes, no yaw") {
      const Vector3d a_B = math::rotation(q).transpose() * a_W;
      const Vector3d expected = 2.0 * std::sin(theta / 2) * Vector3d(6.5 * a_B.x(), 6.5 * a_B.y(), 0.0);
      CHECK((w - expected).norm() < 1e-12);
      CHECK(w.dot(a_B) > 0.0);
      CHECK(std::abs(w.z()) < 1e-12);
    }
  }
  GIVEN("a level vehicle and a setpoint rolled by +0.2 rad about body x") {
    const AttitudeControl ac(unlimited());
    const Vector3d w = ac.update(Quat::Identity(), math::q_axis(Vector3d::UnitX(), 0.2), 0.0);
    THEN("the roll-rate setpoint is positive: 2·MC_ROLL_P·sin(0.1)") {
      CHECK(w.x() == Approx(2 * 6.5 * std::sin(0.1)).epsilon(1e-12));
      CHECK(std::abs(w.y()) < 1e-12);
    }
  }
}

SCENARIO("PX4 attitude P: the yaw weight (Brescianini 2013, q_sp = q_red ⊗ q_yaw)", "[px4][attitude]") {
  GIVEN("a level vehicle and q_sp = q_x(θ) ⊗ q_z(α), which splits into q_red = q_x(θ), q_yaw = q_z(α)") {
    const double theta = 0.6, alpha = 1.2;
    const Quat qd = math::q_axis(Vector3d::UnitX(), theta) * math::q_z(alpha);
    for (double w_yaw : {0.4, 1.0}) {
      WHEN("the yaw weight is " << w_yaw) {
        const AttitudeControl ac(unlimited(w_yaw));
        AttitudeControlTerms terms;
        const Vector3d w = ac.update(Quat::Identity(), qd, 0.0, &terms);
        // Independent: q_x(θ) ⊗ q_z(wα) = (c1 c2, s1 c2, −s1 s2, c1 s2); ω = 2 vec ⊙ (P_r, P_p, P_y / w).
        const double s1 = std::sin(theta / 2), c1 = std::cos(theta / 2);
        const double s2 = std::sin(w_yaw * alpha / 2), c2 = std::cos(w_yaw * alpha / 2);
        THEN("the tracked setpoint keeps the tilt and only w·α of the yaw") {
          CHECK(math::rotation_angle(terms.q_red_WB.conjugate() * math::q_axis(Vector3d::UnitX(), theta)) < 1e-9);
          CHECK(math::rotation_angle(terms.q_red_WB.conjugate() * terms.q_weighted_WB) == Approx(w_yaw * alpha).epsilon(1e-9));
        }
        THEN("ω_sp matches the closed form with the yaw gain MC_YAW_P / w") {
          CHECK(w.x() == Approx(2 * 6.5 * s1 * c2).epsilon(1e-9));
          CHECK(w.y() == Approx(-2 * 6.5 * s1 * s2).epsilon(1e-9));
          CHECK(w.z() == Approx(2 * (2.8 / w_yaw) * c1 * s2).epsilon(1e-9));
        }
      }
    }
    THEN("with w < 1 the yaw part disturbs the tilt correction less (roll larger, pitch coupling smaller)") {
      const Vector3d w04 = AttitudeControl(unlimited(0.4)).update(Quat::Identity(), qd, 0.0);
      const Vector3d w10 = AttitudeControl(unlimited(1.0)).update(Quat::Identity(), qd, 0.0);
      CHECK(w04.x() > w10.x());
      CHECK(std::abs(w04.y()) < std::abs(w10.y()));
    }
  }
  GIVEN("a small pure yaw error ε") {
    const double eps = 1e-4;
    const Vector3d w = AttitudeControl(unlimited(0.4)).update(Quat::Identity(), math::q_z(eps), 0.0);
    THEN("the weight is compensated: ω_z ≈ MC_YAW_P·ε (setProportionalGain)") { CHECK(w.z() == Approx(2.8 * eps).epsilon(1e-6)); }
  }
}

SCENARIO("PX4 attitude P: feed-forward, limits and the antiparallel corner case", "[px4][attitude]") {
  GIVEN("a rolled vehicle on its setpoint with a yawspeed setpoint") {
    const Quat q = math::q_axis(Vector3d::UnitX(), 0.5);
    const Vector3d w = AttitudeControl(unlimited()).update(q, q, 0.8);
    THEN("ω_sp = R^T e_z ψ̇ (W z in body axes)") {
      CHECK((w - 0.8 * Vector3d(0, std::sin(0.5), std::cos(0.5))).norm() < 1e-12);
    }
  }
  GIVEN("PX4's default rate limits and a 160° roll error") {
    const AttitudeControl ac{AttitudeControlParams{}};
    AttitudeControlTerms terms;
    const Vector3d w = ac.update(Quat::Identity(), math::q_axis(Vector3d::UnitX(), 160 * kPi / 180), 0.0, &terms);
    THEN("the roll rate is cut to MC_ROLLRATE_MAX = 220°/s") {
      CHECK(terms.rate_limited);
      CHECK(w.x() == Approx(220 * kPi / 180));
    }
  }
  GIVEN("a setpoint upside down with respect to the vehicle") {
    const AttitudeControl ac(unlimited());
    AttitudeControlTerms terms;
    const Vector3d w = ac.update(Quat::Identity(), math::q_axis(Vector3d::UnitY(), kPi), 0.0, &terms);
    THEN("PX4 falls back to the full setpoint and the output is finite") {
      CHECK(terms.antiparallel);
      CHECK(w.allFinite());
      CHECK(w.norm() == Approx(2 * 6.5));
    }
  }
}

SCENARIO("PX4 bodyzToAttitude: thrust vector and heading to an attitude setpoint", "[px4][attitude]") {
  GIVEN("a thrust vector tilted towards +x and −y and a heading ψ") {
    const Vector3d u(2.0, -1.0, 9.0);
    const double psi = 0.6;
    const AttitudeSetpoint sp = body_z_to_attitude(u, psi);
    const Eigen::Matrix3d R = math::rotation(sp.q_sp_WB);
    THEN("body z is the thrust direction and body x points along the heading") {
      CHECK((R.col(2) - u.normalized()).norm() < 1e-12);
      CHECK(std::abs(R.col(0).dot(Vector3d(-std::sin(psi), std::cos(psi), 0))) < 1e-12);
      CHECK(R.col(0).dot(Vector3d(std::cos(psi), std::sin(psi), 0)) > 0.0);
      CHECK(R.determinant() == Approx(1.0));
      CHECK_FALSE(sp.zero_thrust_guard);
    }
  }
  GIVEN("a vertical thrust vector") {
    const AttitudeSetpoint sp = body_z_to_attitude(Vector3d(0, 0, 5), 0.3);
    THEN("the setpoint is the pure heading rotation q_z(ψ)") {
      CHECK(math::rotation_angle(sp.q_sp_WB.conjugate() * math::q_z(0.3)) < 1e-12);
    }
  }
  GIVEN("a vanishing thrust vector") {
    for (const Vector3d& u : {Vector3d(0, 0, 0), Vector3d(1e-5, -2e-5, 0.0)}) {
      const AttitudeSetpoint sp = body_z_to_attitude(u, -1.1);
      THEN("PX4's guard engages: a finite, (nearly) level setpoint with the heading ψ") {
        CHECK(sp.zero_thrust_guard);
        CHECK(math::to_wxyz(sp.q_sp_WB).allFinite());
        CHECK(math::rotation_angle(sp.q_sp_WB.conjugate() * math::q_z(-1.1)) < 1e-4);
      }
    }
  }
  GIVEN("a downward thrust vector (inverted)") {
    const AttitudeSetpoint sp = body_z_to_attitude(Vector3d(0, 0, -1), 0.4);
    THEN("the nose still points along the heading") {
      const Eigen::Matrix3d R = math::rotation(sp.q_sp_WB);
      CHECK((R.col(0) - Vector3d(std::cos(0.4), std::sin(0.4), 0)).norm() < 1e-12);
      CHECK(R.col(2).z() == Approx(-1.0));
    }
  }
  GIVEN("a horizontal thrust vector") {
    const AttitudeSetpoint sp = body_z_to_attitude(Vector3d(1, 0, 0), 0.4);
    THEN("x_B is set down (the heading cannot be used)") {
      CHECK(sp.horizontal_thrust);
      CHECK((math::rotation(sp.q_sp_WB).col(0) - Vector3d(0, 0, -1)).norm() < 1e-12);
    }
  }
}

namespace {

/// PX4's yaw weighting as PX4 writes it: Quatf(cos(w·acos(q0)), 0, 0, sin(w·asin(q3))), clamped.
Quat weighted_yaw_px4(const Quat& q_mix, double w) {
  const double q0 = std::clamp(q_mix.w(), -1.0, 1.0), q3 = std::clamp(q_mix.z(), -1.0, 1.0);
  return math::quat(std::cos(w * std::acos(q0)), 0.0, 0.0, std::sin(w * std::asin(q3)));
}

/// AttitudeControl::update written out as PX4 writes it (acos / asin yaw weighting, the full rotation
/// matrix for the feed-forward), with the same parameters: the independent reference.
Vector3d attitude_reference(const AttitudeControlParams& p, const Quat& q, const Quat& qd, double yawspeed) {
  const double w = std::clamp(p.yaw_weight, 0.0, 1.0);
  Vector3d gain = p.p;
  if (w > 1e-4) gain.z() /= w;
  Quat qd_red = shortest_arc(math::body_z(q), math::body_z(qd));
  if (std::abs(qd_red.x()) > 1.0 - 1e-5 || std::abs(qd_red.y()) > 1.0 - 1e-5) qd_red = qd;
  else qd_red = qd_red * q;
  const Quat qd_w = qd_red * weighted_yaw_px4(canonical(qd_red.conjugate() * qd), w);
  const Vector3d e = 2.0 * canonical(q.conjugate() * qd_w).vec();
  Vector3d r = e.cwiseProduct(gain) + q.toRotationMatrix().transpose().col(2) * yawspeed;
  for (int i = 0; i < 3; ++i) r[i] = std::clamp(r[i], -p.rate_max[i], p.rate_max[i]);
  return r;
}

}  // namespace

SCENARIO("PX4 attitude P: the atan2 yaw weighting equals PX4's acos / asin form", "[px4][attitude]") {
  GIVEN("yaw rotations q_z(φ) over (−2π, 2π], made canonical, and weights in [0, 1]") {
    for (const double w : {0.0, 0.25, 0.4, 0.7, 1.0}) {
      for (int i = -1000; i <= 1000; ++i) {
        const double phi = 2.0 * kPi * i / 1000.0;
        const Quat q_mix = canonical(math::q_z(phi));
        const Quat a = weighted_yaw(q_mix, w), b = weighted_yaw_px4(q_mix, w);
        CHECK(std::abs(a.w() - b.w()) < 1e-12);
        CHECK(std::abs(a.z() - b.z()) < 1e-12);
        CHECK(a.x() == 0.0);
        CHECK(a.y() == 0.0);
      }
    }
  }
  GIVEN("the corner a yaw error within FLT_EPSILON of 180°, where q0 < 0 survives canonical()") {
    for (const double q0 : {-1e-8, -1e-10, 0.0, 1e-10, 1e-8}) {
      const Quat q_mix = canonical(math::quat(q0, 0.0, 0.0, std::sqrt(1.0 - q0 * q0)));
      const Quat a = weighted_yaw(q_mix, 0.4), b = weighted_yaw_px4(q_mix, 0.4);
      THEN("the result is PX4's") {
        CHECK(std::abs(a.w() - b.w()) < 1e-12);
        CHECK(std::abs(a.z() - b.z()) < 1e-12);
      }
    }
  }
  GIVEN("random attitudes, setpoints and yaw-rate feed-forwards, with and without rate limits") {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-2.0, 2.0);
    for (const double w : {0.4, 1.0, 0.0}) {
      AttitudeControlParams lim;
      lim.yaw_weight = w;
      for (const AttitudeControlParams& p : {unlimited(w), lim}) {
        const AttitudeControl ac(p);
        for (int i = 0; i < 300; ++i) {
          const Quat q = random_attitude(rng), qd = random_attitude(rng);
          const double r = u(rng);
          const Vector3d ref = attitude_reference(p, q, qd, r);
          CHECK((ac.update(q, qd, r) - ref).norm() < 1e-11 * (1.0 + ref.norm()));
          // Near the setpoint (small yaw errors: the hover case).
          const Quat qn = math::normalized(math::q_axis(Vector3d(u(rng), u(rng), u(rng)).normalized(), 1e-3 * u(rng)) * q);
          const Vector3d ref_n = attitude_reference(p, q, qn, r);
          CHECK((ac.update(q, qn, r) - ref_n).norm() < 1e-11 * (1.0 + ref_n.norm()));
        }
      }
    }
  }
}

SCENARIO("PX4 attitude P from the thrust vector: bodyzToAttitude then update(), fused", "[px4][attitude]") {
  // update(q, u, ψ, ψ̇, unit, sp) against the two steps it fuses; its own closed form applies where the tilt
  // error is below 120° and the yaw error not within 0.6° of 180°, the two steps elsewhere.
  const auto check_same = [](const AttitudeControl& ac, const Quat& q, const Vector3d& u, double psi, double r) {
    AttitudeSetpoint sp;
    AttitudeControlTerms t, t_ref;
    const Vector3d w = ac.update(q, u, psi, r, 1.0, sp, &t);
    const AttitudeSetpoint sp_ref = body_z_to_attitude(u, psi);
    const Vector3d w_ref = ac.update(q, sp_ref.q_sp_WB, r, &t_ref);
    const Eigen::Vector4d a = math::to_wxyz(sp.q_sp_WB), b = math::to_wxyz(sp_ref.q_sp_WB);
    CHECK(std::min((a - b).norm(), (a + b).norm()) < 1e-12);  // canonical() may pick either sign at q0 ≈ 0
    CHECK(sp.zero_thrust_guard == sp_ref.zero_thrust_guard);
    CHECK(sp.horizontal_thrust == sp_ref.horizontal_thrust);
    CHECK((w - w_ref).norm() < 1e-12 * (1.0 + w_ref.norm()));
    CHECK((t.e_B - t_ref.e_B).norm() < 1e-12);
    CHECK((math::to_wxyz(t.q_red_WB) - math::to_wxyz(t_ref.q_red_WB)).norm() < 1e-12);
    CHECK((math::to_wxyz(t.q_weighted_WB) - math::to_wxyz(t_ref.q_weighted_WB)).norm() < 1e-12);
    CHECK(t.antiparallel == t_ref.antiparallel);
    CHECK(t.rate_limited == t_ref.rate_limited);
  };
  GIVEN("random attitudes, thrust vectors (every direction, 0.1 to 30 m/s²), headings and yaw rates") {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const double w : {0.4, 1.0, 0.0}) {
      AttitudeControlParams lim;
      lim.yaw_weight = w;
      for (const AttitudeControlParams& p : {unlimited(w), lim}) {
        const AttitudeControl ac(p);
        for (int i = 0; i < 400; ++i) {
          const Quat q = random_attitude(rng);
          const Vector3d thrust = Vector3d(u(rng), u(rng), u(rng)).normalized() * (0.1 + 15.0 * (1.0 + u(rng)));
          check_same(ac, q, thrust, 4.0 * u(rng), u(rng));
          // Near the setpoint (the hover case): the vehicle within 1e-3 rad of the attitude u and ψ ask for.
          const double psi = 4.0 * u(rng);
          const Vector3d up = Vector3d(0.3 * u(rng), 0.3 * u(rng), 1.0) * 9.8;
          const Quat qn = math::normalized(
              math::q_axis(Vector3d(u(rng), u(rng), u(rng)).normalized(), 1e-3 * u(rng)) * body_z_to_attitude(up, psi).q_sp_WB);
          check_same(ac, qn, up, psi, u(rng));
        }
      }
    }
  }
  GIVEN("the borders of the closed form and PX4's corner cases") {
    const AttitudeControl ac(unlimited());
    const Vector3d u(1.0, -2.0, 9.0);
    const double psi = 0.7;
    const Quat qsp = body_z_to_attitude(u, psi).q_sp_WB;
    const Vector3d axis = Vector3d(2.0, 1.0, 0.0).normalized();  // horizontal in the setpoint's body axes
    for (const double deg : {0.0, 1e-6, 60.0, 119.9, 120.1, 150.0, 179.9, 180.0}) {
      const double a = deg * kPi / 180.0;
      check_same(ac, qsp * math::q_axis(axis, a), u, psi, 0.2);            // tilt errors
      check_same(ac, qsp * math::q_axis(Vector3d::UnitZ(), a), u, psi, 0.2);   // yaw errors
      check_same(ac, qsp * math::q_axis(Vector3d::UnitZ(), -a), u, psi, 0.2);
      check_same(ac, qsp * math::q_axis(Vector3d::UnitZ(), a) * math::q_axis(axis, 0.3), u, psi, 0.2);
    }
    for (const double e : {0.0, 1e-9, 1e-3, 0.01, 0.02}) {  // yaw errors around 180° ± 0.57°
      check_same(ac, qsp * math::q_z(kPi - e), u, psi, 0.0);
      check_same(ac, qsp * math::q_z(-kPi + e), u, psi, 0.0);
    }
    for (const Vector3d& v : {Vector3d(0, 0, 0), Vector3d(1e-5, -2e-5, 0), Vector3d(1, 0, 0), Vector3d(1, 0, 1e-7),
                              Vector3d(0.3, 0.2, -5.0), Vector3d(0, 0, -9.8)})
      for (const Quat& q : {Quat::Identity(), math::q_axis(Vector3d::UnitY(), kPi), math::q_axis(Vector3d(1, 1, 0).normalized(), 2.0)})
        check_same(ac, q, v, psi, 0.1);
  }
}

SCENARIO("PX4 attitude P: the weighted-yaw series equals (w/2)·atan t through sin and cos", "[px4][attitude]") {
  GIVEN("weights in [0, 1] and t over [−1/32, 1/32], down to tiny and exactly zero") {
    for (const double w : {0.0, 0.01, 0.4, 0.7, 1.0}) {
      const WeightedYawSeries ser(w);
      double worst = 0.0;
      for (int i = -2000; i <= 2000; ++i) {
        for (const double t : {WeightedYawSeries::kMaxT * i / 2000.0, std::ldexp(1.0, -6 - std::abs(i) % 60) * (i < 0 ? -1 : 1)}) {
          double s, c;
          ser.eval(t, s, c);
          const long double a = 0.5L * w * std::atan(static_cast<long double>(t));
          const long double s_ref = std::sin(a), c_ref = std::cos(a);
          worst = std::max(worst, static_cast<double>(std::abs(c - c_ref) / c_ref));
          if (s_ref != 0.0L) worst = std::max(worst, static_cast<double>(std::abs(s - s_ref) / std::abs(s_ref)));
          else CHECK(s == 0.0);
        }
      }
      THEN("within 3·2⁻⁵³ relative, w = " << w) { CHECK(worst <= 3 * 0x1p-53); }
    }
    const WeightedYawSeries ser(0.4);
    double s, c;
    ser.eval(0.0, s, c);
    THEN("no yaw error gives exactly [1; 0]") {
      CHECK(c == 1.0);
      CHECK(s == 0.0);
    }
  }
}
