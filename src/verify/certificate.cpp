// Lyapunov certificate — see include/quadsim/verify/certificate.hpp for the derivation.
#include "quadsim/verify/certificate.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace quadsim::verify {
namespace {

using Eigen::MatrixXd;

std::string fmt(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}

std::string key(const char* name, int axis) {
  return std::string("controller.") + name + "[" + std::to_string(axis) + "]";
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v) s += (s.empty() ? "" : "; ") + m;
  return s;
}

// Symmetric eigenvalues (ascending).
Eigen::VectorXd sym_eigs(const MatrixXd& S) {
  return Eigen::SelfAdjointEigenSolver<MatrixXd>(S, Eigen::EigenvaluesOnly).eigenvalues();
}

double spectral_norm(const MatrixXd& M) {
  return Eigen::JacobiSVD<MatrixXd>(M).singularValues()(0);
}

nlohmann::json matrix_json(const MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json or_null(bool ok, double x) { return ok ? nlohmann::json(x) : nlohmann::json(nullptr); }

// Basin bounds of Theorem 2's proof (header of omega_tilde_bound()); 0 = nothing certified.
double bound_qtilde0(const Certificate& c, double q_min) {
  if (!c.gain_condition) return 0.0;
  return std::sqrt(4.0 * c.gains.k_q * (1.0 - q_min) / c.gains.inertia.maxCoeff());
}
double bound_ud(const Certificate& c, double u_min, double delta) {
  if (!c.gain_condition || !(u_min > delta)) return 0.0;
  return (u_min - delta) / c.K_norm * std::sqrt(2.0 * c.lambda_min_P / c.gains.inertia.maxCoeff());
}

}  // namespace

ErrorDynamics error_dynamics(const KangGains& g) {
  ErrorDynamics d;
  d.position_mode = g.position_mode();
  const int nb = d.position_mode ? 3 : 2;  // number of 3×3 blocks
  d.dim = 3 * nb;
  d.A = MatrixXd::Zero(d.dim, d.dim);
  d.B = MatrixXd::Zero(d.dim, 3);
  d.K = MatrixXd::Zero(3, d.dim);
  const auto I3 = Eigen::Matrix3d::Identity();
  for (int b = 0; b + 1 < nb; ++b) d.A.block<3, 3>(3 * b, 3 * (b + 1)) = I3;  // chain of integrators
  // Last block row of A is −K (ṽ̇ = −K e + ũ); K's block order follows e.
  if (d.position_mode) d.K.block<3, 3>(0, 0) = g.K_i.asDiagonal();
  d.K.block<3, 3>(0, d.dim - 6) = g.K_x.asDiagonal();
  d.K.block<3, 3>(0, d.dim - 3) = g.K_v.asDiagonal();
  d.A.bottomRows(3) = -d.K;
  d.B.bottomRows(3) = I3;
  return d;
}

std::vector<std::string> gain_violations(const KangGains& g) {
  std::vector<std::string> out;
  // Written as !(x > 0) so that NaN fails too.
  const auto positive = [&](double x, const std::string& name) {
    if (!(x > 0.0) || !std::isfinite(x)) out.push_back(name + ": must be > 0 (got " + fmt(x) + ")");
  };
  for (int a = 0; a < 3; ++a) positive(g.K_v[a], key("K_v", a));
  for (int a = 0; a < 3; ++a) positive(g.K_x[a], key("K_x", a));
  if (g.position_mode()) {
    for (int a = 0; a < 3; ++a) {
      const double ki = g.K_i[a], bound = g.K_v[a] * g.K_x[a];
      if (ki == 0.0)
        out.push_back(key("K_i", a) + ": is 0 while another axis is nonzero; mixed velocity/position mode is not "
                                      "defined (D8): set all K_i to 0 or all to 0 < k_i < k_v*k_x (got 0)");
      else if (!(ki > 0.0 && ki < bound))
        out.push_back(key("K_i", a) + ": must satisfy 0 < k_i < k_v*k_x = " + fmt(bound) + " (got " + fmt(ki) + ")");
    }
  } else if (!g.K_i.allFinite()) {
    out.push_back("controller.K_i: must be finite");
  }
  positive(g.k_q, "controller.k_q");
  positive(g.lambda_q, "controller.lambda_q");
  if (!(g.lambda_u >= 0.0) || !std::isfinite(g.lambda_u))
    out.push_back("controller.lambda_u: must be >= 0 (got " + fmt(g.lambda_u) + ")");
  for (int a = 0; a < 3; ++a) positive(g.K_omega[a], key("K_omega", a));
  for (int a = 0; a < 3; ++a) positive(g.inertia[a], "vehicle.inertia[" + std::to_string(a) + "]");
  return out;
}

std::string q_violation(const MatrixXd& Q, int dim) {
  if (Q.rows() != dim || Q.cols() != dim)
    return "Q must be " + std::to_string(dim) + "x" + std::to_string(dim) + " to match the error state (got " +
           std::to_string(Q.rows()) + "x" + std::to_string(Q.cols()) + ")";
  if (!Q.allFinite()) return "Q must be finite";
  const double scale = Q.cwiseAbs().maxCoeff();
  if ((Q - Q.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale)
    return "Q must be symmetric (max |Q - Q^T| = " + fmt((Q - Q.transpose()).cwiseAbs().maxCoeff()) + ")";
  const double lmin = sym_eigs(0.5 * (Q + Q.transpose()))(0);
  if (!(lmin > 0.0)) return "Q must be positive definite (lambda_min(Q) = " + fmt(lmin) + ")";
  return {};
}

LyapunovSolution solve_lyapunov(const MatrixXd& A, const MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || Q.rows() != n || Q.cols() != n)
    throw std::invalid_argument("solve_lyapunov: A and Q must be square of equal size");
  // Column-major vec: vec(AᵀP) = (I⊗Aᵀ) vec(P), vec(PA) = (Aᵀ⊗I) vec(P).
  const MatrixXd At = A.transpose();
  MatrixXd L = MatrixXd::Zero(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      L.block(i * n, j * n, n, n) += At(i, j) * MatrixXd::Identity(n, n);  // Aᵀ⊗I
      if (i == j) L.block(i * n, j * n, n, n) += At;                        // I⊗Aᵀ
    }
  const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(Q.data(), n * n);
  const Eigen::VectorXd p = L.fullPivLu().solve(-q);
  LyapunovSolution s;
  s.P = Eigen::Map<const MatrixXd>(p.data(), n, n);
  s.P = 0.5 * (s.P + s.P.transpose());
  s.residual = (At * s.P + s.P * A + Q).norm() / Q.norm();
  if (!(s.residual < kLyapunovTolerance))
    throw std::runtime_error("solve_lyapunov: residual " + fmt(s.residual) +
                             " not at round-off (is A Hurwitz?)");
  return s;
}

Certificate certify(const KangGains& gains, const MatrixXd& Q_in, double gravity) {
  std::vector<std::string> bad = gain_violations(gains);
  Certificate c;
  c.gains = gains;
  c.dyn = error_dynamics(gains);
  const int n = c.dyn.dim;
  c.Q = Q_in.size() == 0 ? MatrixXd::Identity(n, n) : Q_in;
  if (const std::string qv = q_violation(c.Q, n); !qv.empty()) bad.push_back(qv);
  if (!(gravity > 0.0)) bad.push_back("gravity must be > 0 (got " + fmt(gravity) + ")");
  if (!bad.empty()) throw std::invalid_argument("certify: " + join(bad));
  c.Q = 0.5 * (c.Q + c.Q.transpose());
  c.gravity = gravity;

  const LyapunovSolution sol = solve_lyapunov(c.dyn.A, c.Q);
  c.P = sol.P;
  c.residual = sol.residual;
  const Eigen::VectorXd ep = sym_eigs(c.P);
  c.lambda_min_P = ep(0);
  c.lambda_max_P = ep(n - 1);
  if (!(c.lambda_min_P > 0.0))  // impossible for Hurwitz A and Q ≻ 0: a solver defect
    throw std::runtime_error("certify: P not positive definite (lambda_min = " + fmt(c.lambda_min_P) + ")");
  c.K_norm = spectral_norm(c.dyn.K);

  const KangGains& g = gains;
  const MatrixXd PB = c.P * c.dyn.B;
  c.eta = sym_eigs(c.Q)(0);
  c.c = spectral_norm(PB);
  c.four_c_sq = 4.0 * c.c * c.c;
  c.gain_lhs = c.eta * g.lambda_u * g.k_q;
  c.gain_rhs = c.four_c_sq;
  c.gain_condition = c.gain_lhs > c.gain_rhs;
  c.gain_ratio = c.gain_lhs / c.gain_rhs;
  c.lambda_u_min = c.four_c_sq / (c.eta * g.k_q);

  const double I_max = g.inertia.maxCoeff();
  c.attitude_rate = 2.0 * g.K_omega.minCoeff() / I_max;
  c.alpha_printed = std::min(c.attitude_rate, g.lambda_q);
  c.alpha_corrected = std::min(c.attitude_rate, 0.5 * g.lambda_q);

  const double lk = g.lambda_u * g.k_q;  // may be 0 (λ_u = 0): then no e-term rate at all
  const double inf = std::numeric_limits<double>::infinity();
  c.rate_e = lk > 0.0 ? (c.eta - c.four_c_sq / lk) / c.lambda_max_P : -inf;
  c.gamma = c.gain_condition ? std::min(c.alpha_corrected, c.rate_e) : 0.0;

  if (lk > 0.0) {
    const MatrixXd M = c.Q - (4.0 / lk) * PB * PB.transpose();
    c.refined_condition = sym_eigs(M)(0) > 0.0;
    c.rate_e_refined = Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd>(M, c.P, Eigen::EigenvaluesOnly)
                           .eigenvalues()(0);
  } else {
    c.rate_e_refined = -inf;
  }
  c.gamma_refined = c.refined_condition ? std::min(c.alpha_corrected, c.rate_e_refined) : 0.0;

  c.omega_tilde_bound_qtilde0 = bound_qtilde0(c, 0.0);
  c.omega_tilde_bound_ud_at_g = bound_ud(c, gravity, 0.0);
  return c;
}

double omega_tilde_bound(const Certificate& c, double u_min, double min_ud_norm, double min_qtilde0) {
  if (!(u_min >= 0.0) || !(min_ud_norm >= 0.0) || !(min_qtilde0 >= 0.0 && min_qtilde0 <= 1.0))
    throw std::invalid_argument("omega_tilde_bound: need u_min >= 0, min_ud_norm >= 0, 0 <= min_qtilde0 <= 1 (got " +
                                fmt(u_min) + ", " + fmt(min_ud_norm) + ", " + fmt(min_qtilde0) + ")");
  return std::min(bound_qtilde0(c, min_qtilde0), bound_ud(c, u_min, min_ud_norm));
}

nlohmann::json to_json(const Certificate& c) {
  using nlohmann::json;
  json j;
  j["mode"] = c.dyn.position_mode ? "position" : "velocity";
  j["A_dims"] = {c.dyn.A.rows(), c.dyn.A.cols()};
  j["B_dims"] = {c.dyn.B.rows(), c.dyn.B.cols()};
  j["Q_is_identity"] = c.Q.isIdentity(0.0);
  j["P"] = matrix_json(c.P);
  j["lyapunov_residual"] = c.residual;
  j["lambda_min_P"] = c.lambda_min_P;
  j["lambda_max_P"] = c.lambda_max_P;
  j["K_norm"] = c.K_norm;
  j["eta"] = c.eta;
  j["c"] = c.c;
  j["four_c_sq"] = c.four_c_sq;
  j["gain_condition"] = {{"lhs", c.gain_lhs}, {"rhs", c.gain_rhs}, {"holds", c.gain_condition},
                         {"ratio", c.gain_ratio}, {"lambda_u_min", c.lambda_u_min},
                         {"rule", "eta*lambda_u*k_q > 4c^2 (Theorem 2); not invariant under Q -> sQ (D15)"}};
  j["theorem1"] = {{"attitude_rate", c.attitude_rate}, {"alpha_printed", c.alpha_printed},
                   {"alpha_corrected", c.alpha_corrected},
                   {"note", "alpha_corrected = min(2 lmin(K_w)/lmax(I_f), lambda_q/2) (D7); valid between flips"}};
  j["rate_e"] = c.rate_e;
  j["gamma"] = or_null(c.gain_condition, c.gamma);
  j["gamma_note"] = c.gain_condition
                        ? "gamma = min(2 lmin(K_w)/lmax(I_f), lambda_q/2, (eta - 4c^2/(lambda_u k_q))/lmax(P))"
                        : "gain condition fails: no decay rate certified";
  j["refined"] = {{"holds", c.refined_condition}, {"rate_e", c.rate_e_refined},
                  {"gamma", or_null(c.refined_condition, c.gamma_refined)},
                  {"rule", "Q - 4/(lambda_u k_q) PB B^T P > 0"}};
  j["omega_tilde_bound_qtilde0"] = or_null(c.gain_condition, c.omega_tilde_bound_qtilde0);
  j["omega_tilde_bound_ud_at_g"] = or_null(c.gain_condition, c.omega_tilde_bound_ud_at_g);
  j["gravity"] = c.gravity;
  return j;
}

}  // namespace quadsim::verify
