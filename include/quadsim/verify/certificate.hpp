// Lyapunov certificate of a controller configuration — paper Theorems 1 and 2, (34)–(36); SPEC §4 "Error-state
// layout" and "Monitor", §6 D7, D8, D14, D15, §7.
//
// Everything here is a property of the gains alone (no trajectory): the error dynamics (A, B, K) of SPEC §4, the
// Hurwitz conditions, the Lyapunov matrix P of (35), the gain condition of Theorem 2 and the decay rates and
// ω̃(0)-basin bounds that follow from V of (34):
//
//     V = ½ ω̃_rᵀ I_f ω̃_r + 2 k_q (1 − q̃0) + eᵀ P e,     AᵀP + PA + Q = 0                     (34),(35)
//     V̇ = −ω̃_rᵀK_ω ω̃_r − λ k_q ‖q̃_v‖² − eᵀQe + 2 eᵀPB ũ,   λ = λ_q + λ_u ν²,  ‖ũ‖ ≤ 2ν‖q̃_v‖   (36), Lemma 2
//
// Rate derivation (implemented in certify(); every step is a per-term bound, valid while q̃0 ≥ 0, i.e. between the
// sign flips of D7):
//   * −ω̃_rᵀK_ω ω̃_r ≤ −λmin(K_ω)‖ω̃_r‖² ≤ −(2λmin(K_ω)/λmax(I_f)) · ½ω̃_rᵀI_f ω̃_r.
//   * ‖q̃_v‖² = (1 − q̃0)(1 + q̃0), so −λ_q k_q‖q̃_v‖² = −λ_q (1 + q̃0)/2 · 2k_q(1 − q̃0) ≤ −(λ_q/2) · 2k_q(1 − q̃0)
//     (D7: the printed α = λ_q drops the factor (1 + q̃0)/2 ∈ [½, 1]; it is tight at q̃0 = 0, ν → 0).
//   * With a = ‖e‖, b = ν‖q̃_v‖: −eᵀQe − λ_u k_q b² + 2eᵀPBũ ≤ −(η a² − 4c ab + λ_u k_q b²) and
//     min_b (λ_u k_q b² − 4c ab) = −4c²a²/(λ_u k_q), so this is ≤ −(η − 4c²/(λ_u k_q)) a²
//     ≤ −((η − 4c²/(λ_u k_q))/λmax(P)) · eᵀPe. Positive iff η λ_u k_q > 4c² (Theorem 2's gain condition).
//   Hence V̇ ≤ −γV with γ = min(2λmin(K_ω)/λmax(I_f), λ_q/2, (η − 4c²/(λ_u k_q))/λmax(P)) — SPEC §7's formula.
//   A sharper (still sufficient) e-term keeps the direction of PB: 2eᵀPBũ ≤ 4‖BᵀPe‖ b gives
//   −eᵀ(Q − (4/(λ_u k_q)) PBBᵀP) e; reported as the "refined" condition/rate (not in the paper or SPEC). For Q = ηI
//   the refined condition coincides with the paper's (PBBᵀP has top eigenvalue c²), but its rate is larger.
// Q scaling (D15): Q → sQ gives P → sP, c → sc, so the condition holds iff s < gain_ratio(Q): any λ_u > 0 is
// certifiable by a small enough Q, at the price of the ‖u_d‖ basin bound (∝ √s, via λmin(sP)).
//
// Units: gains in SI (K_v 1/s, K_x 1/s², K_i 1/s³, k_q N m, K_ω N m s, λ_q 1/s, λ_u s/m², inertia kg m²);
// rates in 1/s; ω̃ bounds in rad/s; u in m/s².
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "quadsim/model/vehicle.hpp"

namespace quadsim::verify {

using model::kStandardGravity;  ///< g of SPEC §1 [m/s²], defined once in model/vehicle.hpp

/// Diagonal gains per axis (SPEC §1). K_i all zero ⇒ velocity mode (6-state e = [x̃; ṽ]); otherwise position mode
/// (9-state e = [w; x̃; ṽ]) and every k_i must be nonzero (D8: a mixed mode is not defined).
struct KangGains {
  Eigen::Vector3d K_v = Eigen::Vector3d::Zero();      ///< velocity gain [1/s]
  Eigen::Vector3d K_x = Eigen::Vector3d::Zero();      ///< position gain [1/s²]
  Eigen::Vector3d K_i = Eigen::Vector3d::Zero();      ///< integral gain [1/s³]
  double k_q = 0.0;                                   ///< quaternion gain [N m]
  double lambda_q = 0.0;                              ///< (30) constant part [1/s]
  double lambda_u = 0.0;                              ///< (30) ‖u_d‖² coefficient [s³/m²]
  Eigen::Vector3d K_omega = Eigen::Vector3d::Zero();  ///< K_ω diagonal [N m s]
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();  ///< I_f diagonal [kg m²]

  bool position_mode() const { return (K_i.array() != 0.0).any(); }
};

/// ė = A e + B ũ, u_d = ẍ_d + g e_z − K e (SPEC §4, D8). Blocks are 3×3 diagonal, ordered exactly as SPEC §4:
/// velocity A = [[0, I], [−K_x, −K_v]], B = [0; I], K = [K_x, K_v];
/// position A = [[0, I, 0], [0, 0, I], [−K_i, −K_x, −K_v]], B = [0; 0; I], K = [K_i, K_x, K_v].
struct ErrorDynamics {
  Eigen::MatrixXd A, B, K;
  bool position_mode = false;
  int dim = 0;  ///< 6 or 9
};

/// Builds A, B, K for the mode selected by gains.K_i (no validation; see gain_violations()).
ErrorDynamics error_dynamics(const KangGains& gains);

/// Every violated precondition, one message each, naming the config key and the rule, e.g.
/// "controller.K_i[1]: must satisfy 0 < k_i < k_v*k_x = 10 (got 12)". Empty ⇔ valid. Rules: per axis k_v > 0,
/// k_x > 0 (velocity-mode Hurwitz); position mode additionally 0 < k_i < k_v k_x (Routh for s³ + k_v s² + k_x s + k_i)
/// on every axis; k_q > 0, λ_q > 0, λ_u ≥ 0, K_ω > 0, vehicle.inertia > 0. NaN violates every rule.
std::vector<std::string> gain_violations(const KangGains& gains);

/// Why Q is not a valid weight of (35) (empty string if it is): must be dim×dim, finite, symmetric, positive definite.
std::string q_violation(const Eigen::MatrixXd& Q, int dim);

/// Result of a Lyapunov solve AᵀP + PA + Q = 0 (35).
struct LyapunovSolution {
  Eigen::MatrixXd P;
  double residual = 0.0;  ///< ‖AᵀP + PA + Q‖_F / ‖Q‖_F after symmetrisation
};

/// Solves (35) via the Kronecker form (I⊗Aᵀ + Aᵀ⊗I) vec(P) = −vec(Q) with a full-pivot LU (n ≤ 9 ⇒ ≤ 81 unknowns),
/// then symmetrises P. Precondition: A Hurwitz (else the system is singular); Q square of A's size.
/// Throws std::runtime_error if the residual is not at round-off (≥ kLyapunovTolerance).
LyapunovSolution solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);
inline constexpr double kLyapunovTolerance = 1e-10;

/// The certificate. All rates in 1/s, bounds in rad/s.
struct Certificate {
  KangGains gains;
  ErrorDynamics dyn;
  Eigen::MatrixXd Q, P;
  double residual = 0.0;                      ///< relative Frobenius residual of (35)
  double lambda_min_P = 0.0, lambda_max_P = 0.0;
  double K_norm = 0.0;                        ///< spectral norm of the 3×dim K (max over axes of the row norm)

  // Theorem 2 gain condition η λ_u k_q > 4c² (not scale invariant in Q: lhs ∝ s, rhs ∝ s², D15).
  double eta = 0.0;                           ///< λmin(Q)
  double c = 0.0;                             ///< ‖PB‖ (spectral)
  double four_c_sq = 0.0;                     ///< 4c²
  double gain_lhs = 0.0, gain_rhs = 0.0;      ///< η λ_u k_q, 4c²
  bool gain_condition = false;                ///< lhs > rhs
  double gain_ratio = 0.0;                    ///< lhs / rhs
  double lambda_u_min = 0.0;                  ///< 4c²/(η k_q): smallest λ_u satisfying the condition (strictly above)

  // Theorem 1 (D7).
  double attitude_rate = 0.0;                 ///< 2 λmin(K_ω)/λmax(I_f)
  double alpha_printed = 0.0;                 ///< min(attitude_rate, λ_q) — the paper's (wrong) α
  double alpha_corrected = 0.0;               ///< min(attitude_rate, λ_q/2), valid for q̃0 ≥ 0

  // Theorem 2 overall rate V̇ ≤ −γV (see the derivation at the top); gamma = 0 when the gain condition fails.
  double rate_e = 0.0;                        ///< (η − 4c²/(λ_u k_q))/λmax(P) (negative when the condition fails)
  double gamma = 0.0;                         ///< min(attitude_rate, λ_q/2, rate_e) if gain_condition, else 0

  // Refined e-term (sharper than the paper's Cauchy–Schwarz on ‖PB‖): M = Q − (4/(λ_u k_q)) PBBᵀP.
  bool refined_condition = false;             ///< M ≻ 0 (implied by gain_condition; equivalent if Q = ηI)
  double rate_e_refined = 0.0;                ///< min over e of eᵀMe / eᵀPe (−inf if λ_u = 0)
  double gamma_refined = 0.0;                 ///< min(attitude_rate, λ_q/2, rate_e_refined) if refined, else 0

  // Theorem 2 basin bounds on ‖ω̃(0)‖ with DT shaping (e(0) = 0, q̃(0) = 1); see omega_tilde_bound(). 0 when the
  // gain condition fails (V is then not certified non-increasing, so nothing is certified).
  double omega_tilde_bound_qtilde0 = 0.0;     ///< keeps q̃0 ≥ 0 for all t: sqrt(4 k_q/λmax(I_f))
  double omega_tilde_bound_ud_at_g = 0.0;     ///< keeps ‖u_d‖ ≥ 0 for u_min = g: g/‖K‖ · sqrt(2λmin(P)/λmax(I_f))
  double gravity = kStandardGravity;          ///< g used for the field above
};

/// Certifies a configuration. Q empty ⇒ identity of the mode's dimension (SPEC §4 Monitor).
/// Throws std::invalid_argument listing every violation (gain_violations(), then q_violation()).
Certificate certify(const KangGains& gains, const Eigen::MatrixXd& Q = Eigen::MatrixXd(),
                    double gravity = kStandardGravity);

/// Largest ‖ω̃(0)‖ [rad/s] certified by the proof of Theorem 2 (DT shaping ⇒ e(0) = 0, q̃(0) = 1, so
/// V(0) = ½ ω̃(0)ᵀI_f ω̃(0) ≤ ½ λmax(I_f)‖ω̃(0)‖², and V non-increasing), the smaller of
///   q̃0 ≥ q_min:      2k_q(1 − q̃0) ≤ V(0)           ⇒ ‖ω̃(0)‖ ≤ sqrt(4 k_q (1 − q_min)/λmax(I_f))
///   ‖u_d‖ ≥ δ:        λmin(P)‖e‖² ≤ V(0), ‖u_d‖ ≥ u_min − ‖K‖‖e‖ ⇒ ‖ω̃(0)‖ ≤ (u_min − δ)/‖K‖ · sqrt(2λmin(P)/λmax(I_f))
/// u_min = inf_t ‖ẍ_d + g e_z‖ over the desired trajectory [m/s²] (trajectory-dependent), min_ud_norm = δ ≥ 0,
/// min_qtilde0 = q_min ∈ [0, 1]. Returns 0 if the gain condition fails or u_min ≤ δ. Throws std::invalid_argument on
/// out-of-range arguments. (The paper's ‖e₂‖ ≤ ‖ω̃(0)‖ sqrt(‖I_f‖/λmin(P)) drops the ½: valid but √2 loose.)
double omega_tilde_bound(const Certificate& cert, double u_min, double min_ud_norm, double min_qtilde0);

/// JSON report: mode, A/B dims, P (nested arrays), residual, eigenvalues of P, gain condition, Theorem 1 rates,
/// γ (null with a note when the gain condition fails), refined rate, ω̃(0) bounds (null when not certified).
nlohmann::json to_json(const Certificate& cert);

}  // namespace quadsim::verify
