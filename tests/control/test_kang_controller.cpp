// SPEC.md §3–§5: the controller's analytic derivatives, the closed-loop identity (19), DT shaping at
// t = 0, the sign rule, and closed-loop behaviour. Derivatives are checked against central finite
// differences of their own signals along the *continuous* closed loop (the law evaluated inside the
// right-hand side, no hold), where they are exact derivatives.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <random>

#include "../support/test_configs.hpp"
#include "../support/checked_flight.hpp"
#include "quadsim/control/kang_controller.hpp"
#include "quadsim/sim/simulation.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using Eigen::Vector3d;
using Eigen::Vector4d;
using nlohmann::json;

namespace {

json kang_doc(const std::string& mode, const json& initial_state, const json& reference, const json& K_i = {0, 0, 0},
              double duration = 2.0) {
  json v = testing::sim_vehicle_json();
  return {{"vehicle", v},
          {"initial_state", initial_state},
          {"simulation", {{"duration", duration}, {"output_rate_hz", 100}, {"integrator", testing::cvode_json(1e-9, 1e-11)}}},
          {"controller",
           {{"type", "kang"}, {"rate_hz", 400}, {"attitude_mode", mode}, {"K_v", {2.5, 2.5, 2.5}}, {"K_x", {4, 4, 4}},
            {"K_i", K_i}, {"k_q", 1.9684}, {"K_omega", {0.2263, 0.2263, 0.2263}}, {"lambda_q", 0.125},
            {"lambda_u", 0.3426}, {"k_psi", 2.0}}},
          {"reference", reference}};
}

json tilted_state(double deg, const Vector3d& axis = Vector3d(1, 0.5, 0), const Vector3d& v = Vector3d(0.3, -0.2, 0.1),
                  const Vector3d& w = Vector3d(0.4, -0.3, 0.2)) {
  return {{"position", {0.5, -0.2, 1.0}},
          {"velocity", {v.x(), v.y(), v.z()}},
          {"body_rate", {w.x(), w.y(), w.z()}},
          {"attitude", {{"axis_angle", {{"axis", {axis.x(), axis.y(), axis.z()}}, {"angle_deg", deg}}}}}};
}

// A smooth reference with non-zero jerk and snap and a turning heading.
json circle_reference(bool rate_matched = false) {
  return {{"type", "circle"}, {"radius", 2.0}, {"angular_rate", 1.0},
          {"heading", {{"psi0", 0.3}, {"rate", 0.4}}},
          {"dt_shaping", {{"enabled", true}, {"a", 2.0}, {"rate_matched", rate_matched}}}};
}

/// The continuous closed loop: plant state (13), q_d (4, mode T's controller state), w (3).
struct ContinuousLoop {
  std::shared_ptr<const sim::FlightModel> model;
  const control::KangController* ctrl;
  control::KangController::State st;
  using Aug = Eigen::Matrix<double, 20, 1>;

  explicit ContinuousLoop(const json& doc) {
    model = std::make_shared<const sim::FlightModel>(io::parse_config(doc, "test"));
    ctrl = &std::get<control::KangController>(model->controller());
  }

  Aug initial() {
    const auto& s = model->config().initial_state;
    const model::StateVector x = model::make_state(s.position_W, s.velocity_W, s.attitude_WB, s.body_rate_B);
    st = ctrl->initial_state(x, 0.0);
    // q_d(0) as the sampled controller builds it at k = 0.
    control::KangController::State tmp = st;
    control::ControlOutput out;
    control::KangDiagnostics diag;
    REQUIRE(ctrl->update(0.0, x, tmp, out, diag));
    Aug a = Aug::Zero();
    a.head<13>() = x;
    a.segment<4>(13) << tmp.q_d_prev.w(), tmp.q_d_prev.x(), tmp.q_d_prev.y(), tmp.q_d_prev.z();
    return a;
  }

  control::KangLawTerms terms(double t, const Aug& a) const {
    control::KangLawTerms o;
    const model::StateVector x = a.head<13>();
    const math::Quat qd = math::quat(a[13], a[14], a[15], a[16]);
    REQUIRE(ctrl->law(t, x, st.dt, a.segment<3>(17), qd, Vector4d::Zero(), o));
    return o;
  }

  Aug rhs(double t, const Aug& a) const {
    const control::KangLawTerms o = terms(t, a);
    model::PlantInput u;
    u.f_t = o.f_t;
    u.tau_B = o.tau_B;
    u.h_r = 0.0;  // I_r = 0 in the simulation vehicle
    Aug d = Aug::Zero();
    model->plant().derivatives(a.data(), u, d.data());
    const math::Quat qd = math::quat(a[13], a[14], a[15], a[16]);
    const math::Quat qd_dot = math::pure(0.5 * o.Omega_d) * qd;  // inertial rate: q̇_d = ½ [0; Ω_d] ⊗ q_d
    d.segment<4>(13) << qd_dot.w(), qd_dot.x(), qd_dot.y(), qd_dot.z();
    d.segment<3>(17) = o.e.segment<3>(3);  // ẇ = x̃ (position mode; unused in velocity mode)
    return d;
  }

  /// RK4 from (t, a) over `span` (either sign) in steps of at most 1e-5 s.
  Aug flow(double t, Aug a, double span) const {
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(span) / 1e-5)));
    const double h = span / n;
    for (int i = 0; i < n; ++i) {
      const Aug k1 = rhs(t, a), k2 = rhs(t + h / 2, a + h / 2 * k1), k3 = rhs(t + h / 2, a + h / 2 * k2),
                k4 = rhs(t + h, a + h * k3);
      a += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      t += h;
    }
    return a;
  }
};

template <class V> double rel_err(const V& analytic, const V& fd) {
  return (analytic - fd).norm() / std::max(1e-3, analytic.norm());
}

math::Quat random_unit(std::mt19937_64& g) {
  std::normal_distribution<double> N;
  Vector4d v(N(g), N(g), N(g), N(g));
  v.normalize();
  return math::quat(v[0], v[1], v[2], v[3]);
}

}  // namespace


SCENARIO("Analytic derivatives match central differences along the continuous closed loop", "[control][derivatives]") {
  for (const std::string mode : {"transport", "explicit"}) {
    for (const bool position_mode : {false, true}) {
      GIVEN("mode " + mode + (position_mode ? ", position mode K_i = 2" : ", velocity mode")) {
        ContinuousLoop loop(kang_doc(mode, tilted_state(50), circle_reference(),
                                     position_mode ? json{2, 2, 2} : json{0, 0, 0}));
        ContinuousLoop::Aug a = loop.initial();
        const double t_mid = 0.35;  // mid-transient: every error and derivative is far from zero
        a = loop.flow(0.0, a, t_mid);
        const double d = 1e-4;
        const ContinuousLoop::Aug ap = loop.flow(t_mid, a, d), am = loop.flow(t_mid, a, -d);
        const control::KangLawTerms o = loop.terms(t_mid, a), op = loop.terms(t_mid + d, ap),
                                om = loop.terms(t_mid - d, am);
        auto fd = [&](auto get) { return decltype(get(o))((get(op) - get(om)) / (2 * d)); };
        WHEN("each analytic derivative is compared with the difference quotient of its signal") {
          const double tol = 1e-5;
          CHECK(rel_err(o.u_d_dot, fd([](const auto& z) { return z.u_d; })) < tol);
          CHECK(rel_err(o.u_d_ddot, fd([](const auto& z) { return z.u_d_dot; })) < tol);
          CHECK(rel_err(o.n_dot, fd([](const auto& z) { return z.n; })) < tol);
          CHECK(rel_err(o.n_ddot, fd([](const auto& z) { return z.n_dot; })) < tol);
          CHECK(rel_err(o.Omega_d_dot, fd([](const auto& z) { return z.Omega_d; })) < tol);
          CHECK(rel_err(o.w_d_dot_B, fd([](const auto& z) { return z.w_d_B; })) < tol);
          CHECK(rel_err(o.w_r_dot_B, fd([](const auto& z) { return z.w_r_B; })) < tol);
          CHECK(std::abs(o.s_dot - (op.s - om.s) / (2 * d)) < tol * std::max(1e-3, std::abs(o.s_dot)));
          CHECK(std::abs(o.h_dot - (op.h - om.h) / (2 * d)) < tol * std::max(1e-3, std::abs(o.h_dot)));
          CHECK(std::abs(o.lambda_dot - (op.lambda - om.lambda) / (2 * d)) < tol * std::max(1e-3, std::abs(o.lambda_dot)));
          // The derivative really is non-trivial here (the check would pass vacuously at rest).
          CHECK(o.u_d_ddot.norm() > 0.1);
          CHECK(o.Omega_d_dot.norm() > 0.1);
        }
        THEN("Ω_d is the angular velocity of q_d, whose z axis stays on n") {
          // Ω_d = 2 vec(q̇_d ⊗ q_d*), with q̇_d by central difference of the algebraic (mode E) or
          // transported (mode T) q_d.
          const math::Quat qp = op.q_d, qm = om.q_d, q0 = o.q_d;
          const Vector4d qdot = (math::to_wxyz(qp) - math::to_wxyz(qm)) / (2 * d);
          const math::Quat qdot_q = math::quat(qdot[0], qdot[1], qdot[2], qdot[3]) * q0.conjugate();
          CHECK(rel_err(o.Omega_d, Vector3d(2 * qdot_q.vec())) < 1e-5);
          CHECK((math::body_z(o.q_d) - o.n).norm() < 1e-9);
        }
      }
    }
  }
}

SCENARIO("Closed-loop identity (19) along the continuous closed loop", "[control][identity19]") {
  for (const std::string mode : {"transport", "explicit"}) {
    GIVEN("mode " + mode + ", a tilted spinning start, a circle reference") {
      ContinuousLoop loop(kang_doc(mode, tilted_state(60), circle_reference()));
      ContinuousLoop::Aug a = loop.initial();
      const Vector3d I(0.0181, 0.0181, 0.0362), Kw = Vector3d::Constant(0.2263);
      const double kq = 1.9684, d = 1e-4;
      double t = 0.0, worst = 0.0;
      for (int i = 0; i < 8; ++i) {
        a = loop.flow(t, a, 0.1);
        t += 0.1;
        const control::KangLawTerms o = loop.terms(t, a), op = loop.terms(t + d, loop.flow(t, a, d)),
                                om = loop.terms(t - d, loop.flow(t, a, -d));
        const Vector3d wtr_dot = (op.w_tilde_r_B - om.w_tilde_r_B) / (2 * d);
        const Vector3d w = a.segment<3>(model::StateIndex::kBodyRate);
        const Vector3d r = I.cwiseProduct(wtr_dot) + o.w_tilde_r_B.cross(I.cwiseProduct(w)) +
                           Kw.cwiseProduct(o.w_tilde_r_B) + kq * o.q_tilde.vec();
        const double scale = (Kw.cwiseProduct(o.w_tilde_r_B)).norm() + kq * o.q_tilde.vec().norm();
        worst = std::max(worst, r.norm() / scale);
      }
      THEN("I_f ω̃̇_r + ω̃_r × I_f ω + K_ω ω̃_r + k_q q̃_v = 0 to the difference quotient's accuracy") {
        CHECK(worst < 1e-6);
      }
    }
  }
}

SCENARIO("DT shaping makes the first sample error-free", "[control][dt]") {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const math::Quat q0 = random_unit(g);
    if (math::body_z(q0).z() < -0.99) continue;  // mode T k = 0 needs p_min(n) away from inversion
    const Vector3d x0(U(g), U(g), U(g)), v0(U(g), U(g), U(g)), w0(U(g), U(g), U(g));
    for (const bool rm : {false, true}) {
      const json st = {{"position", {x0.x(), x0.y(), x0.z()}},
                       {"velocity", {v0.x(), v0.y(), v0.z()}},
                       {"body_rate", {w0.x(), w0.y(), w0.z()}},
                       {"attitude", {{"quaternion", {q0.w(), q0.x(), q0.y(), q0.z()}}}}};
      for (const std::string mode : {"transport", "explicit"}) {
        const auto model = std::make_shared<const sim::FlightModel>(
            io::parse_config(kang_doc(mode, st, circle_reference(rm)), "test"));
        const auto& ctrl = std::get<control::KangController>(model->controller());
        const model::StateVector x = model::make_state(x0, v0, q0, w0);
        auto state = ctrl.initial_state(x, 0.0);
        control::ControlOutput out;
        control::KangDiagnostics diag;
        REQUIRE(ctrl.update(0.0, x, state, out, diag));
        CHECK(diag.e.head<6>().norm() < 1e-12);
        CHECK(diag.q_tilde.w() == Approx(1.0).margin(1e-12));
        CHECK((diag.u_d_W - 9.806 * math::body_z(q0)).norm() < 1e-12);  // s0 = g by default
        if (rm) CHECK(diag.w_tilde_B.norm() < 1e-10);
        else CHECK((diag.w_tilde_B - w0).norm() < 1e-10);  // ω_d(0) = 0
      }
    }
  }
}

namespace {
/// The first controller sample (k = 0) at rest at position p with attitude q.
struct FirstSample {
  bool ok = false;
  control::KangController::State st;  ///< after update(): st.q_d_prev is the q_d of step 6
  control::ControlOutput out;
  control::KangDiagnostics diag;
};
FirstSample first_sample(const control::KangController& ctrl, const Vector3d& p, const math::Quat& q) {
  const model::StateVector x = model::make_state(p, Vector3d::Zero(), q, Vector3d::Zero());
  FirstSample f;
  f.st = ctrl.initial_state(x, 0.0);
  f.ok = ctrl.update(0.0, x, f.st, f.out, f.diag);
  return f;
}
/// Mode T, no DT shaping, hover reference at the origin with ψ_d = 0, for a vehicle at rest g/2 above
/// it: u_d = g e_z − K_x (g/2) e_z = −g e_z (K_x = 4; halving and doubling are exact in binary), so
/// the thrust is commanded exactly downwards, n = −e_z, where p_min(n) of SPEC step 6 (k = 0) is undefined.
json inverted_command_doc() {
  return kang_doc("transport", {{"position", {0.0, 0.0, 9.806 / 2}}},
                  {{"type", "hover"}, {"position", {0.0, 0.0, 0.0}}, {"heading", {{"psi0", 0.0}, {"rate", 0.0}}},
                   {"dt_shaping", {{"enabled", false}}}});
}
bool all_finite(const FirstSample& f) {
  return f.out.rotor_speed_sq.allFinite() && f.out.plant.tau_B.allFinite() && std::isfinite(f.out.plant.f_t) &&
         math::to_wxyz(f.st.q_d_prev).allFinite() && math::to_wxyz(f.diag.q_tilde).allFinite() &&
         f.diag.w_tilde_r_B.allFinite();
}
}  // namespace

SCENARIO("Mode T at k = 0 with the thrust commanded exactly downwards: q_d is the measured attitude turned minimally onto n",
         "[control][transport][inverted]") {
  GIVEN("a vehicle rolled 90° about x with heading 0.7 rad, at rest g/2 above a hover reference, no DT shaping") {
    const auto model = std::make_shared<const sim::FlightModel>(io::parse_config(inverted_command_doc(), "test"));
    const auto& ctrl = std::get<control::KangController>(model->controller());
    const Vector3d p(0.0, 0.0, 9.806 / 2);
    const math::Quat q = math::q_z(0.7) * math::q_axis(Vector3d::UnitX(), math::kPi / 2);
    WHEN("the first sample is evaluated at q and at −q") {
      const FirstSample a = first_sample(ctrl, p, q);
      const FirstSample b = first_sample(ctrl, p, math::quat(-q.w(), -q.x(), -q.y(), -q.z()));
      REQUIRE(a.ok);
      REQUIRE(b.ok);
      const Vector3d n = a.diag.u_d_W * (1.0 / a.diag.ud_norm);  // as step 3 computes it
      const Vector3d b3 = math::body_z(q);                        // (sin 0.7, −cos 0.7, 0)
      THEN("n = −e_z: the special case of step 6 (1 + n_z ≤ 1e-12) is entered, where the generic formula fails") {
        CHECK((a.diag.u_d_W - Vector3d(0.0, 0.0, -9.806)).norm() < 1e-12);
        CHECK(1.0 + n.z() <= 1e-12);
        // p_min(n) ⊗ q_z(ψ_d), the k = 0 formula outside the special case, is not a unit quaternion
        // here (0·∞ = NaN, or a near-zero quaternion if 1 + n_z rounds to one ulp): a finite unit q_d
        // can only have come from the special case.
        const math::Quat generic = math::p_min(n) * math::q_z(a.diag.psi_d);
        CHECK_FALSE(std::abs(generic.norm() - 1.0) < 0.5);
        CHECK(all_finite(a));
        CHECK(all_finite(b));
        CHECK(b3.dot(n) > -1.0 + 1e-12);  // tilted: the p_between sub-case, not the antiparallel fallback
      }
      THEN("q_d = p_between(b3, n) ⊗ q = q_z(0.7) ⊗ q_x(π) = (0, cos 0.35, sin 0.35, 0), with R(q_d) e_z = n (SPEC step 6)") {
        // Hand computation: b3 × n = (cos 0.7, sin 0.7, 0) and b3·n = 0, so p_between(b3, n) is the 90°
        // turn about that horizontal axis, q_z(0.7) q_x(π/2) q_z(−0.7); times q it gives q_z(0.7) q_x(π).
        // Its heading stays the vehicle's (the factor q_z(0.7)), not ψ_d = 0.
        const Vector4d expected(0.0, std::cos(0.35), std::sin(0.35), 0.0);
        CHECK((math::to_wxyz(a.st.q_d_prev) - expected).norm() < 1e-12);
        CHECK((math::to_wxyz(b.st.q_d_prev) + expected).norm() < 1e-12);  // −q gives −q_d (stored before the sign rule)
        CHECK((math::body_z(a.st.q_d_prev) - Vector3d(0.0, 0.0, -1.0)).norm() < 1e-12);
        CHECK(a.st.q_d_prev.w() != q.w());  // not the antiparallel fallback q_d = q
      }
      THEN("q̃ = q_d* ⊗ q = (1/√2, −1/√2, 0, 0): the 90° between b3 and n, the least any q_d with R(q_d) e_z = n allows") {
        const Vector4d expected(std::sqrt(0.5), -std::sqrt(0.5), 0.0, 0.0);
        CHECK((math::to_wxyz(a.diag.q_tilde) - expected).norm() < 1e-12);
        CHECK_FALSE(a.diag.sign_flipped);
        CHECK(math::rotation_angle(a.diag.q_tilde) == Approx(std::acos(b3.dot(n))).margin(1e-12));
      }
      THEN("q and −q give the same q̃, torque and rotor command") {
        CHECK((math::to_wxyz(a.diag.q_tilde) - math::to_wxyz(b.diag.q_tilde)).norm() < 1e-15);
        CHECK(a.diag.sign_flipped == b.diag.sign_flipped);
        CHECK((a.out.plant.tau_B - b.out.plant.tau_B).norm() < 1e-15);
        CHECK(a.out.plant.f_t == b.out.plant.f_t);
        CHECK((a.out.rotor_speed_sq - b.out.rotor_speed_sq).norm() < 1e-9);
        CHECK(a.out.plant.f_t == Approx(1.5 * 9.806).epsilon(1e-14));  // f_t = m ν = m g
      }
    }
  }
}

SCENARIO("Mode T at k = 0, thrust commanded exactly against an upright body: the antiparallel fallback is reached",
         "[control][transport][inverted]") {
  GIVEN("an upright vehicle with heading 0.7 rad at rest g/2 above a hover reference, no DT shaping (n = −e_z = −b3)") {
    const auto model = std::make_shared<const sim::FlightModel>(io::parse_config(inverted_command_doc(), "test"));
    const auto& ctrl = std::get<control::KangController>(model->controller());
    const Vector3d p(0.0, 0.0, 9.806 / 2);
    const math::Quat q = math::q_z(0.7);
    WHEN("the first sample is evaluated at q and at −q") {
      const FirstSample a = first_sample(ctrl, p, q);
      const FirstSample b = first_sample(ctrl, p, math::quat(-q.w(), -q.x(), -q.y(), -q.z()));
      REQUIRE(a.ok);
      REQUIRE(b.ok);
      const Vector3d n = a.diag.u_d_W * (1.0 / a.diag.ud_norm);
      const Vector3d b3 = math::body_z(q);
      THEN("both sub-cases' preconditions hold and p_between(b3, n) is undefined, yet the sample is finite") {
        CHECK(1.0 + n.z() <= 1e-12);
        CHECK_FALSE(b3.dot(n) > -1.0 + 1e-12);
        CHECK_FALSE(std::abs(math::p_between(b3, n).norm() - 1.0) < 0.5);  // 0·∞: the other sub-case would give NaN
        CHECK(all_finite(a));
        CHECK(all_finite(b));
        CHECK(a.st.q_d_prev.norm() == Approx(1.0).margin(1e-12));
        CHECK((math::to_wxyz(a.diag.q_tilde) - math::to_wxyz(b.diag.q_tilde)).norm() < 1e-15);
        CHECK((a.out.plant.tau_B - b.out.plant.tau_B).norm() < 1e-15);
      }
    }
  }
}

SCENARIO("Mode T at k = 0, thrust commanded exactly against an upright body: R(q_d) e_z = n (SPEC step 6)",
         "[control][transport][inverted]") {
  // Every q_d with R(q_d) e_z = n = −b3 differs from q by a half turn about a horizontal body axis, so
  // q̃0 = 0 and q̃3 = 0. The former fallback q_d = q gave q̃ = 1, τ = 0 and a hover thrust: the vehicle
  // stayed g/2 above the reference for good (a 10 s flight ended at z = 4.903 m, status ok).
  const auto model = std::make_shared<const sim::FlightModel>(io::parse_config(inverted_command_doc(), "test"));
  const auto& ctrl = std::get<control::KangController>(model->controller());
  const FirstSample a = first_sample(ctrl, Vector3d(0.0, 0.0, 9.806 / 2), math::q_z(0.7));
  REQUIRE(a.ok);
  CHECK((math::body_z(a.st.q_d_prev) - Vector3d(0.0, 0.0, -1.0)).norm() < 1e-12);
  CHECK(std::abs(a.diag.q_tilde.w()) < 1e-12);
  CHECK(std::abs(a.diag.q_tilde.z()) < 1e-12);
}

namespace {
verify::CheckedFlight fly_doc(const json& doc, sim::TrajectoryLog* log = nullptr) {
  const io::Config c = io::parse_config(doc, "test");
  verify::CheckedSimulator s(test::checked_model(c));
  return s.fly(c.initial_state, log);
}
verify::CheckedFlight fly_file(const std::string& name, sim::TrajectoryLog* log = nullptr,
                           const std::function<void(io::Config&)>& edit = {}) {
  io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/" + name);
  if (edit) edit(c);
  verify::CheckedSimulator s(test::checked_model(c));
  return s.fly(c.initial_state, log);
}
}  // namespace

SCENARIO("Sign symmetry: q and −q give the same flight", "[control][sign]") {
  const math::Quat q = math::q_axis(Vector3d(0.2, 1, 0.4).normalized(), 2.2);
  auto st = [&](double sgn) {
    return json{{"velocity", {0.5, 0, -0.3}}, {"body_rate", {0.2, 0.1, -0.3}},
                {"attitude", {{"quaternion", {sgn * q.w(), sgn * q.x(), sgn * q.y(), sgn * q.z()}}}}};
  };
  for (const std::string mode : {"transport", "explicit", "paper"}) {
    const json ref = {{"type", "hover"}, {"dt_shaping", {{"enabled", true}}}};
    const sim::FlightResult a = fly_doc(kang_doc(mode, st(+1), ref, {0, 0, 0}, 3.0));
    const sim::FlightResult b = fly_doc(kang_doc(mode, st(-1), ref, {0, 0, 0}, 3.0));
    INFO("mode " << mode);
    CHECK((model::position_W(a.final_state) - model::position_W(b.final_state)).norm() < 1e-9);
    CHECK((model::body_rate_B(a.final_state) - model::body_rate_B(b.final_state)).norm() < 1e-9);
    CHECK(model::attitude_WB(a.final_state).angularDistance(model::attitude_WB(b.final_state)) < 1e-9);
  }
}

SCENARIO("Shipped scenarios converge", "[control][convergence]") {
  struct Case {
    const char* file;
    double pos, vel, att_deg;
    bool hover;  // ends in hover: the vehicle must also be level
  };
  // Bounds: hover recoveries settle to numerical zero within 10 s (slowest pole 1.25 1/s); velocity
  // steps end 4 s after the last raw step (e^{−1.25·4} ≈ 7e-3 of the step); the sine is tracked.
  const Case cases[] = {{"tilt30_recovery.json", 1e-4, 1e-4, 0.01, true},
                        {"tilt170_dt.json", 1e-3, 1e-3, 0.01, true},
                        {"tilt170_no_dt.json", 1e-3, 1e-3, 0.01, true},
                        {"impl_gains_tilt30.json", 1e-3, 1e-3, 0.01, true},
                        {"position_mode_ki2.json", 1e-3, 1e-3, 0.01, true},
                        {"paper_fig3a_velocity_step.json", 0.01, 0.02, 0.1, false},
                        {"paper_fig3b_sine.json", 1e-3, 1e-3, 0.01, false},
                        {"paper_fig3c_flip.json", 0.01, 0.01, 0.1, true}};
  for (const Case& c : cases) {
    const sim::FlightResult r = fly_file(c.file);
    const sim::FinalErrors e = sim::final_errors(r);
    INFO(c.file << ": pos " << e.position_error << " vel " << e.velocity_error << " att " << e.attitude_error_deg);
    CHECK(r.status == sim::FlightStatus::Ok);
    CHECK(e.position_error < c.pos);
    CHECK(e.velocity_error < c.vel);
    CHECK(e.attitude_error_deg < c.att_deg);
    if (c.hover) CHECK(math::tilt_angle(model::attitude_WB(r.final_state)) < 1e-3);
  }
}

SCENARIO("The flip turns a full 360° in pitch and returns to level hover", "[control][flip]") {
  sim::TrajectoryLog log;
  const sim::FlightResult r = fly_file("paper_fig3c_flip.json", &log);
  REQUIRE(r.status == sim::FlightStatus::Ok);
  double total = 0.0, prev = 0.0, max_tilt = 0.0;
  bool first = true;
  for (const auto& row : log.rows()) {
    const Vector3d b3 = math::body_z(math::quat(row[7], row[8], row[9], row[10]));
    const double a = std::atan2(b3.x(), b3.z());  // pitch-plane angle of the thrust axis
    if (!first) total += math::wrap(a - prev);
    prev = a;
    first = false;
    max_tilt = std::max(max_tilt, row[37]);
  }
  CHECK(std::abs(total) == Approx(2 * math::kPi).margin(0.01));
  CHECK(max_tilt > 179.0);
  CHECK(sim::final_errors(r).velocity_error < 0.01);
}

SCENARIO("Tracking: random attitude with 1 m/s, velocity step and sine", "[control][tracking]") {
  GIVEN("a random attitude with a 1 m/s initial velocity") {
    std::mt19937_64 g(11);
    const math::Quat q = random_unit(g);
    const json st = {{"velocity", {0.6, -0.8, 0.0}}, {"attitude", {{"quaternion", {q.w(), q.x(), q.y(), q.z()}}}}};
    const sim::FlightResult r =
        fly_doc(kang_doc("transport", st, {{"type", "hover"}, {"dt_shaping", {{"enabled", true}}}}, {0, 0, 0}, 10.0));
    const sim::FinalErrors e = sim::final_errors(r);
    CHECK(r.status == sim::FlightStatus::Ok);
    CHECK(e.position_error < 1e-3);
    CHECK(e.attitude_error_deg < 0.01);
  }
  GIVEN("the Fig. 3a velocity step") {
    sim::TrajectoryLog log;
    fly_file("paper_fig3a_velocity_step.json", &log);
    // Asserted tracking bound: |ṽ(t)| ≤ 1.5 Σ_i |Δv_i| e^{−(t − t_i)} over the steps at 1, 3, 6 s
    // (|Δv| = 1, 0.5, 1 m/s). With an instantaneous attitude the error dynamics s² + 2.5 s + 4 would
    // give |ṽ| ≤ 1.281 |Δv| e^{−1.25 (t − t_i)}; the inner loop (K_ω/I ≈ 12.5 1/s) lags by ~0.1 s,
    // which makes the response slower (measured: 0.229 m/s at 1.6 s after the first step against the
    // ideal 0.173), so the asserted rate is 1 1/s.
    const double t_i[] = {1.0, 3.0, 6.0}, dv[] = {1.0, 0.5, 1.0};
    double worst = 0.0;
    for (const auto& row : log.rows()) {
      const double t = row[0];
      double env = 0.0;
      for (int i = 0; i < 3; ++i)
        if (t > t_i[i]) env += 1.5 * dv[i] * std::exp(-(t - t_i[i]));
      if (t <= t_i[0]) env = 1e-9;  // before the first step the vehicle hovers exactly
      worst = std::max(worst, (Vector3d(row[4], row[5], row[6]) - Vector3d(row[21], row[22], row[23])).norm() / env);
    }
    CHECK(worst < 1.0);
  }
  GIVEN("the Fig. 3b sine") {
    sim::TrajectoryLog log;
    fly_file("paper_fig3b_sine.json", &log);
    double worst = 0.0;
    for (const auto& row : log.rows())
      if (row[0] > 4.0) worst = std::max(worst, (Vector3d(row[4], row[5], row[6]) - Vector3d(row[21], row[22], row[23])).norm());
    CHECK(worst < 5e-3);  // the law has exact feed-forward of jerk and snap: only the DT transient remains
  }
}

SCENARIO("Saturated actuator: a 30° recovery with a 10 rad/s roll rate clips the rotors and still converges",
         "[control][saturation]") {
  GIVEN("tilt30_recovery.json with Ω_max = 1.7 Ω_h, the saturated actuator, ω(0) = (10, 0, 0) rad/s, every sample logged") {
    // Without the roll rate the 30° DT recovery peaks at 635 rad/s and never reaches Ω_max = 1015 rad/s:
    // the clip would not be exercised. Stopping 10 rad/s needs more differential thrust than the rotors
    // have, so the command leaves [0, Ω_max²] on one side or both.
    io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
    c.vehicle.max_rotor_speed = 1.7 * c.vehicle.hover_rotor_speed();
    c.controller.kang.actuator = control::Actuator::Saturated;
    c.initial_state.body_rate_B = Vector3d(10.0, 0.0, 0.0);
    c.simulation.output_rate_hz = c.controller.rate_hz;  // one log row per controller sample
    const double wmax = 1.7 * std::sqrt(1.5 * 9.806 / (4 * 1.031e-5));
    REQUIRE(c.vehicle.max_rotor_speed == Approx(wmax).epsilon(1e-12));
    WHEN("it is flown") {
      sim::TrajectoryLog log;
      const auto model = test::checked_model(c);
      verify::CheckedSimulator s(model);
      const verify::CheckedFlight r = s.fly(c.initial_state, &log);
      REQUIRE(log.rows().size() == static_cast<std::size_t>(c.samples() + 1));
      // A clipped rotor is stored as sqrt(0) = 0 or sqrt(Ω_max²) = Ω_max; an unclipped command lands on
      // either value exactly with probability zero.
      const double w_top = c.vehicle.max_rotor_speed;
      long at_zero = 0, at_max = 0, clipped = 0;
      double top = 0.0, worst_wrench = 0.0;
      for (const auto& row : log.rows()) {
        bool lo = false, hi = false;
        for (int i = 14; i < 18; ++i) {
          top = std::max(top, row[i]);
          lo = lo || row[i] == 0.0;
          hi = hi || std::abs(row[i] - w_top) <= 1e-12 * w_top;
        }
        at_zero += lo;
        at_max += hi;
        clipped += lo || hi;
        // What the plant received, (τ, f_t), is M Ω² of the stored (clipped) speeds. The ideal actuator
        // would log Ω = 0 too for a negative Ω² but pass the unclipped wrench, which differs from M Ω².
        if (lo || hi) {
          const Vector4d w(row[14], row[15], row[16], row[17]);
          const Vector4d mu = model->flight().plant().mixer().wrench(w.cwiseProduct(w));
          const Vector4d logged(row[30], row[31], row[32], row[29]);
          worst_wrench = std::max(worst_wrench, (mu - logged).cwiseAbs().maxCoeff());  // [N m], [N]
        }
      }
      THEN("the actuator clipped on " + std::to_string(clipped) + " samples (" + std::to_string(at_zero) +
           " with a rotor at 0, " + std::to_string(at_max) + " at Ω_max)") {
        CHECK(clipped >= 20);
        CHECK(at_zero >= 10);
        CHECK(at_max >= 10);
        CHECK(top <= wmax * (1 + 1e-12));
        CHECK(worst_wrench < 1e-9);  // the plant got M Ω²_clipped on those samples (SPEC step 11)
      }
      THEN("the flight still converges") {
        const sim::FinalErrors e = sim::final_errors(r);
        INFO("pos " << e.position_error << " vel " << e.velocity_error << " att " << e.attitude_error_deg << " rate "
                    << e.body_rate_error);
        CHECK(r.status == sim::FlightStatus::Ok);
        CHECK(e.position_error < 1e-3);
        CHECK(e.velocity_error < c.checks.converged_velocity);
        CHECK(e.attitude_error_deg < c.checks.converged_attitude_deg);
        CHECK(e.body_rate_error < c.checks.converged_body_rate);
      }
    }
  }
}

namespace {
/// V (34) at a flip sample as it would have been without the step-7 sign rule: the rule turns q̃ into
/// −q̃, so ω̃_r = ω̃ + λ q̃_v becomes ω̃ − λ q̃_v = ω̃_r − 2λ q̃_v and 2k_q(1 − q̃0) becomes 2k_q(1 + q̃0);
/// eᵀPe is untouched. From the logged (post-rule) q̃, ω̃_r, ‖u_d‖ and V of that row.
double V_without_sign_rule(const sim::TrajectoryLog::Row& row, const io::Config& c) {
  const control::KangParams& p = c.controller.kang;
  const Vector3d I = c.vehicle.inertia;
  const double nu = row[24], q0 = row[25];
  const Vector3d qv(row[26], row[27], row[28]), wtr(row[34], row[35], row[36]);
  const double lambda = p.lambda_q + p.lambda_u * nu * nu;
  const Vector3d wtr_pre = wtr - 2.0 * lambda * qv;
  return row[38] - 0.5 * wtr.dot(I.cwiseProduct(wtr)) + 0.5 * wtr_pre.dot(I.cwiseProduct(wtr_pre)) -
         2.0 * p.k_q * (1.0 - q0) + 2.0 * p.k_q * (1.0 + q0);
}
double qtilde_dot(const sim::TrajectoryLog::Row& a, const sim::TrajectoryLog::Row& b) {
  return a[25] * b[25] + a[26] * b[26] + a[27] * b[27] + a[28] * b[28];
}
/// A flight whose attitude error grows through 180° at t = 5 ms (see the scenario below); `sign` = −1
/// starts from −q(0), the same attitude.
io::Config sign_flip_config(double sign = 1.0) {
  io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
  c.dt_shaping.enabled = false;
  const math::Quat q = math::q_axis(Vector3d(1, 0, 1).normalized(), 179.0 * math::kPi / 180.0);
  c.initial_state.attitude_WB = math::quat(sign * q.w(), sign * q.x(), sign * q.y(), sign * q.z());
  c.initial_state.body_rate_B = 30.0 * Vector3d(1.7, 0.0, -1.0).normalized();
  c.simulation.output_rate_hz = c.controller.rate_hz;  // one log row per controller sample: the flip is logged
  return c;
}
}  // namespace

SCENARIO("The sign rule flips q̃ when q̃0 crosses zero: V jumps there and the monitor excludes that instant (D7)",
         "[control][sign]") {
  GIVEN("mode T without DT shaping, 179° off about (1, 0, 1)/√2, spinning at 30 rad/s so that the error grows past 180°") {
    // q̃(0) = q(0) (n = e_z, ψ_d = 0 at a hover start without DT): q̃0(0) = cos 89.5° = 0.0087. ω(0) is
    // chosen so that q̃0̇ = −½ q̃_v·ω̃ < 0 (the error grows through 180°) while ω̃ᵀ I_f q̃_v < 0: with
    // I_zz = 2 I_xx the rule's jump ΔV = −2λ ω̃ᵀ I_f q̃_v (D7) is then positive — a rise of V that the
    // monitor must not count.
    const io::Config c = sign_flip_config();
    REQUIRE(c.controller.kang.attitude_mode == control::AttitudeMode::Transport);
    WHEN("it is flown") {
      sim::TrajectoryLog log;
      verify::CheckedSimulator s(test::checked_model(c));
      const verify::CheckedFlight r = s.fly(c.initial_state, &log);
      const auto& rows = log.rows();
      REQUIRE(rows.size() == static_cast<std::size_t>(c.samples() + 1));
      REQUIRE(r.monitor);
      const auto& m = *r.monitor;
      // The first flip instant: sign_flipped (logged as qtilde_flip) is set where, before the rule, q̃0 < 0
      // (kang_controller.cpp step 7: flipped = q̃0 < 0, then q̃ ← −q̃).
      std::size_t k = 0;
      for (std::size_t i = 1; i < rows.size() && k == 0; ++i)
        if (rows[i][39] == 1.0 && rows[i - 1][39] == 0.0) k = i;
      REQUIRE(k > 0);
      const auto &prev = rows[k - 1], &flip = rows[k];
      const double t_flip = flip[0];
      const double V_prev = prev[38], V_flip = flip[38], V_norule = V_without_sign_rule(flip, c);
      const double rise = (V_flip - V_prev) / V_prev;
      INFO("flip at t = " << t_flip << " s: q̃0 " << prev[25] << " → " << -flip[25] << " before the rule; V " << V_prev
                          << " → " << V_flip << " (" << rise << "), " << V_norule << " without the rule; monitor: flips "
                          << m.flips << ", increases " << m.increases << ", max relative increase "
                          << m.max_relative_increase << " at t = " << m.t_max_relative_increase);
      THEN("at that sample q̃0 < 0 before the rule: the rule negated q̃, which otherwise jumps to its antipode") {
        CHECK(t_flip > 0.0);
        CHECK(prev[25] > 0.0);               // q̃0 ≥ 0 before the crossing, not flipped
        CHECK(-flip[25] < 0.0);              // pre-rule q̃0 = −(logged q̃0)
        CHECK(qtilde_dot(prev, flip) < -0.99);  // the logged q̃ is the antipode of the continuation ...
        double min_dot = 1.0;                   // ... and moves continuously wherever the flag does not change
        for (std::size_t i = 1; i < rows.size(); ++i)
          if (rows[i][39] == rows[i - 1][39]) min_dot = std::min(min_dot, qtilde_dot(rows[i - 1], rows[i]));
        CHECK(min_dot > 0.99);
        double min_q0 = 1.0;
        for (const auto& row : rows) min_q0 = std::min(min_q0, row[25]);
        CHECK(min_q0 >= 0.0);
        CHECK(m.flips >= 1);
      }
      THEN("V jumps up at the flip by the rule alone, and the monitor's monotonicity check leaves it out") {
        CHECK(V_flip > V_prev);
        CHECK(V_norule < V_prev);  // without the rule V would have kept decreasing
        CHECK(rise > c.checks.lyapunov_rise_tolerance);  // had it been counted, lyapunov_nonincreasing would fail
        CHECK(rise > m.max_relative_increase);
        CHECK(m.t_max_relative_increase != t_flip);
      }
      THEN("the flight still converges") {
        const sim::FinalErrors e = sim::final_errors(r);
        CHECK(r.status == sim::FlightStatus::Ok);
        CHECK(e.position_error < c.checks.converged_position);
        CHECK(e.velocity_error < c.checks.converged_velocity);
        CHECK(e.attitude_error_deg < c.checks.converged_attitude_deg);
        CHECK(e.body_rate_error < c.checks.converged_body_rate);
      }
    }
  }
}

SCENARIO("From −q(0) the same flip is excluded too: the monitor excludes the instants where the sign rule's choice "
         "changes, not every flagged sample",
         "[control][sign]") {
  // The flight of the scenario above from −q(0): the same motion, but q̃0 < 0 before the rule from k = 0
  // on, so sign_flipped is set until the crossing at t = 5 ms and clear afterwards. A monitor that skipped
  // the flagged samples (3999 of 4001 from +q(0), 2 from −q(0)) counted the unflagged crossing: V's jump
  // of +32.8 % became max_relative_increase and lyapunov_nonincreasing failed from −q(0) only. The jump
  // sits where the flag *changes*; excluding those instants makes the verdict sign-invariant.
  const io::Config c = sign_flip_config(-1.0);
  sim::TrajectoryLog log;
  verify::CheckedSimulator s(test::checked_model(c));
  const verify::CheckedFlight r = s.fly(c.initial_state, &log);
  REQUIRE(r.monitor);
  const auto& rows = log.rows();
  std::size_t k = 0;
  for (std::size_t i = 1; i < rows.size() && k == 0; ++i)
    if (rows[i][39] != rows[i - 1][39]) k = i;
  REQUIRE(k > 0);
  const double rise = (rows[k][38] - rows[k - 1][38]) / rows[k - 1][38];
  CHECK(rise > c.checks.lyapunov_rise_tolerance);
  CHECK(rise > r.monitor->max_relative_increase);
  CHECK(r.monitor->t_max_relative_increase != rows[k][0]);
}
