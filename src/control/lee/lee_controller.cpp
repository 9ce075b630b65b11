// Lee, Leok & McClamroch, CDC 2010, (6)–(16), in quadsim's z-up frames; the derivation of the signs and of
// the analytic Ω_d, Ω̇_d is at the top of include/quadsim/control/lee/lee_controller.hpp.
#include "quadsim/control/lee/lee_controller.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace quadsim::control {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kMinThrust = 1e-9;   // abort below this ‖A‖/m [m/s²] (b3_d undefined), as SPEC §4 step 3
constexpr double kMinHeading = 1e-9;  // abort below this ‖b3_d × b1c‖ (b2_d undefined)

/// (½(M − Mᵀ))^∨: the vee map of the skew part. Equals M^∨ for skew M; for R_dᵀR it is e_R (CDC (8)).
Vector3d vee_skew(const Matrix3d& M) {
  return 0.5 * Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
}

/// u = c/‖c‖ and its first two derivatives from c, ċ, c̈ (‖c‖ > 0): u̇ = (ċ − (u·ċ)u)/‖c‖,
/// ü = (c̈ − (u·c̈)u)/‖c‖ − 2 (u·ċ)/‖c‖ u̇ − ‖u̇‖² u.
void unit_derivatives(const Vector3d& c, double c_norm, const Vector3d& c_dot, const Vector3d& c_ddot, Vector3d& u,
                      Vector3d& u_dot, Vector3d& u_ddot) {
  const double inv = 1.0 / c_norm;
  u = c * inv;
  const double uc = u.dot(c_dot);
  u_dot = (c_dot - uc * u) * inv;
  u_ddot = (c_ddot - u.dot(c_ddot) * u) * inv - 2.0 * uc * inv * u_dot - u_dot.squaredNorm() * u;
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("LeeController: " + what);
}

}  // namespace

double attitude_error_function(const Matrix3d& R_d, const Matrix3d& R) {
  return 0.5 * (3.0 - (R_d.transpose() * R).trace());
}

Vector3d attitude_error_vector(const Matrix3d& R_d, const Matrix3d& R) { return vee_skew(R_d.transpose() * R); }

LeeParams LeeParams::scaled_from_paper(const model::VehicleParams& v) {
  using P = LeePaperExample;
  const Vector3d ratio = v.inertia.cwiseQuotient(P::inertia());
  const double r_J = ratio.mean();
  LeeParams p;
  p.k_x = P::k_x_per_mass * v.mass;
  p.k_v = P::k_v_per_mass * v.mass;
  p.k_R = P::k_R * r_J;
  p.k_Omega = P::k_Omega * r_J;
  return p;
}

LeeController::LeeController(const model::VehicleParams& vehicle, const LeeParams& params, Reference reference,
                             double period)
    : vehicle_(vehicle), mixer_(vehicle), params_(params), reference_(std::move(reference)), T_(period) {
  auto gain_ok = [](double k) { return std::isfinite(k) && k >= 0.0; };
  require(gain_ok(params.k_x), "k_x must be finite and >= 0");
  require(gain_ok(params.k_v), "k_v must be finite and >= 0");
  require(gain_ok(params.k_R), "k_R must be finite and >= 0");
  require(gain_ok(params.k_Omega), "k_Omega must be finite and >= 0");
  require(std::isfinite(period) && period > 0.0, "period must be finite and > 0");
  require(std::isfinite(vehicle.mass) && vehicle.mass > 0.0, "vehicle mass must be > 0");
  require(vehicle.inertia.allFinite() && (vehicle.inertia.array() > 0.0).all(), "vehicle inertia must be > 0");
}

LeeController::State LeeController::initial_state(const model::StateVector& /*x0*/, double /*t0*/) const {
  return State{};
}

bool LeeController::law(double t, const model::StateVector& x, const State& /*state*/, LeeTerms& o) const {
  const LeeParams& p = params_;
  const double m = vehicle_.mass, g = vehicle_.gravity;
  const Vector3d e_z = Vector3d::UnitZ();

  o.desired = reference_.evaluate(t);
  const DesiredSignals& d = o.desired;

  // CDC (11), (12): errors.
  o.e_x_W = model::position_W(x) - d.x;
  o.e_v_W = model::velocity_W(x) - d.v;

  // The desired thrust force (CDC (13)/(15) in z-up: A = −k_x e_x − k_v e_v + m g e_z + m ẍ_d).
  o.A_W = -p.k_x * o.e_x_W - p.k_v * o.e_v_W + m * d.a;
  o.A_W.z() += m * g;
  o.A_norm = o.A_W.norm();
  if (!(o.A_norm >= kMinThrust * m)) {
    o.failure = ControllerFailure::ThrustBelowFloor;
    o.failure_value = o.A_norm / m;
    o.failure_floor = kMinThrust;
    return false;
  }

  o.q_WB = math::normalized(model::attitude_WB(x));
  o.R_WB = math::rotation(o.q_WB);
  const Matrix3d& R = o.R_WB;
  const Vector3d b3 = R.col(2);
  const Vector3d w_B = model::body_rate_B(x);

  // CDC (15): the thrust is A projected on the current body z axis.
  o.f = o.A_W.dot(b3);

  // Ȧ and Ä (see the header): ė_v and ë_v from the plant model with this evaluation's f.
  const Vector3d b3_dot = R * w_B.cross(e_z);  // d/dt (R e_z) = R Ω̂ e_z
  const Vector3d e_v_dot = (o.f / m) * b3 - g * e_z - d.a;
  o.A_dot_W = -p.k_x * o.e_v_W - p.k_v * e_v_dot + m * d.j;
  const double f_dot = o.A_dot_W.dot(b3) + o.A_W.dot(b3_dot);
  const Vector3d e_v_ddot = (f_dot / m) * b3 + (o.f / m) * b3_dot - d.j;
  o.A_ddot_W = -p.k_x * e_v_dot - p.k_v * e_v_ddot + m * d.s;

  // b3_d = A/‖A‖ (CDC (13)) with its derivatives.
  unit_derivatives(o.A_W, o.A_norm, o.A_dot_W, o.A_ddot_W, o.b3_d_W, o.b3_d_dot_W, o.b3_d_ddot_W);
  const Vector3d& b3d = o.b3_d_W;
  const Vector3d& b3d_dot = o.b3_d_dot_W;
  const Vector3d& b3d_ddot = o.b3_d_ddot_W;

  // Heading direction b1c(ψ_d) and its derivatives.
  const double c = std::cos(d.psi), s = std::sin(d.psi);
  o.b1c_W = Vector3d(c, s, 0.0);
  const Vector3d b1c_perp(-s, c, 0.0);  // d b1c / dψ
  const Vector3d b1c_dot = d.psi_dot * b1c_perp;
  const Vector3d b1c_ddot = d.psi_ddot * b1c_perp - d.psi_dot * d.psi_dot * o.b1c_W;

  // b2_d = b3_d × b1c/‖·‖ (CDC (14)), b1_d = b2_d × b3_d, with derivatives.
  const Vector3d C = b3d.cross(o.b1c_W);
  const double C_norm = C.norm();
  if (!(C_norm >= kMinHeading)) {
    o.failure = ControllerFailure::HeadingUndefined;
    o.failure_value = C_norm;
    o.failure_floor = kMinHeading;
    return false;
  }
  const Vector3d C_dot = b3d_dot.cross(o.b1c_W) + b3d.cross(b1c_dot);
  const Vector3d C_ddot = b3d_ddot.cross(o.b1c_W) + 2.0 * b3d_dot.cross(b1c_dot) + b3d.cross(b1c_ddot);
  Vector3d b2d, b2d_dot, b2d_ddot;
  unit_derivatives(C, C_norm, C_dot, C_ddot, b2d, b2d_dot, b2d_ddot);
  const Vector3d b1d = b2d.cross(b3d);
  const Vector3d b1d_dot = b2d_dot.cross(b3d) + b2d.cross(b3d_dot);
  const Vector3d b1d_ddot = b2d_ddot.cross(b3d) + 2.0 * b2d_dot.cross(b3d_dot) + b2d.cross(b3d_ddot);

  o.R_d.col(0) = b1d;
  o.R_d.col(1) = b2d;
  o.R_d.col(2) = b3d;
  o.R_d_dot.col(0) = b1d_dot;
  o.R_d_dot.col(1) = b2d_dot;
  o.R_d_dot.col(2) = b3d_dot;
  o.R_d_ddot.col(0) = b1d_ddot;
  o.R_d_ddot.col(1) = b2d_ddot;
  o.R_d_ddot.col(2) = b3d_ddot;
  // Ω̂_d = R_dᵀṘ_d; Ω̇̂_d = Ṙ_dᵀṘ_d + R_dᵀR̈_d, whose first term is symmetric (= Ω̂_dᵀΩ̂_d).
  o.Omega_d_D = vee_skew(o.R_d.transpose() * o.R_d_dot);
  o.Omega_d_dot_D = vee_skew(o.R_d.transpose() * o.R_d_ddot);

  // CDC (6), (8), (9): attitude errors.
  const Matrix3d E = o.R_d.transpose() * R;  // R_dᵀR
  o.Psi = 0.5 * (3.0 - E.trace());
  o.e_R_B = vee_skew(E);
  const Vector3d w_d_B = E.transpose() * o.Omega_d_D;          // RᵀR_d Ω_d
  const Vector3d w_d_dot_B = E.transpose() * o.Omega_d_dot_D;  // RᵀR_d Ω̇_d
  o.e_Omega_B = w_B - w_d_B;

  // CDC (16): M = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J(Ω̂ RᵀR_d Ω_d − RᵀR_d Ω̇_d). No G_a term (Lee's model has none).
  const Vector3d& J = vehicle_.inertia;
  o.M_B = -p.k_R * o.e_R_B - p.k_Omega * o.e_Omega_B + w_B.cross(J.cwiseProduct(w_B)) -
          J.cwiseProduct(w_B.cross(w_d_B) - w_d_dot_B);
  return true;
}

bool LeeController::update(double t, const model::StateVector& x, State& state, ControlOutput& out,
                           Diagnostics& diag) const {
  LeeTerms o;
  const bool ok = law(t, x, state, o);

  diag.has_tracking = true;
  diag.x_d_W = o.desired.x;
  diag.v_d_W = o.desired.v;
  diag.a_d_W = o.desired.a;
  diag.j_d_W = o.desired.j;
  diag.psi_d = o.desired.psi;
  diag.u_d_W = o.A_W / vehicle_.mass;  // desired thrust vector per unit mass, direction b3_d [m/s²]
  diag.ud_norm = o.A_norm / vehicle_.mass;
  if (!ok) {
    diag.failure = o.failure;
    diag.failure_value = o.failure_value;
    diag.failure_floor = o.failure_floor;
    return false;
  }

  control::actuate(vehicle_, mixer_, params_.actuator, o.f, o.M_B, out);

  // The attitude error as a rotation R_dᵀR (the monitor compares its angle; q and −q give the same angle).
  const Matrix3d E = o.R_d.transpose() * o.R_WB;
  diag.attitude_error = math::normalized(math::Quat(E));
  diag.rate_error = o.e_Omega_B.norm();
  ++state.k;
  return true;
}

}  // namespace quadsim::control
