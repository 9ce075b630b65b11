// The flights of `quadsim falsify`: one flight from an explicit initial state, a claim's robustness
// margin from its verdict, and the batch evaluator that flies a search's points on the thread pool.
#pragma once

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "quadsim/montecarlo/falsify.hpp"
#include "quadsim/montecarlo/fly_state.hpp"  // to_initial_state
#include "quadsim/montecarlo/search_space.hpp"
#include "quadsim/verify/checked_flight.hpp"
#include "quadsim/verify/monitor.hpp"

namespace quadsim::montecarlo {

/// The claim called `name` (verify::kClaimNames), or −1.
int claim_index(const std::string& name);

/// The robustness margin of claim `claim` of a monitored flight: how far its value is from failing,
/// normalised by the threshold's magnitude s = |threshold| (1 if the threshold is 0); dimensionless.
///   ud_bounded_away_from_zero, qtilde0_bounded_away_from_zero:  (value − threshold)/s
///   lyapunov_nonincreasing, converged (value = the error nearest to failing):  (threshold − value)/s
///   exponential_decay: the rule that decides it: (ln C − envelope excess)/ln C for the envelope, (r² −
///     r²_min)/r²_min for the fit quality (when r²_min > 0), (r − u − γ_min)/s when it holds (the least of
///     these three), (r + u − γ_min)/s when it fails on the rate; r the fitted rate, u its ripple bound.
/// Negative exactly when the monitor's verdict is `fails`, ≥ 0 exactly when it `holds`, and +inf
/// when the claim is not judged (a solver failure, nothing to decay): never a violation. A failure
/// without a distance (a NaN value, a flight that diverged or whose controller failed, for the
/// claims that fail outright then) is −inf; a failure whose distance rounds to 0 is −2^−1074.
double claim_margin(const verify::KangClaimsResult& m, int claim, const verify::ChecksConfig& checks);

/// What one flight of a search tells about one claim.
struct FalsifyFlight {
  std::string status = "not_flown";  ///< "ok", "diverged", "solver_failure", "controller_failure"
  std::string message;
  verify::Verdict verdict;           ///< the claim's verdict (outcome, value, threshold)
  double margin = std::numeric_limits<double>::infinity();  ///< claim_margin
  /// Theorem 2's assumptions for this flight (KangClaimsResult::assumptions).
  verify::Tristate assumptions = verify::Tristate::Unknown;
  double omega_tilde0 = std::numeric_limits<double>::quiet_NaN();        ///< ‖ω̃(0)‖ [rad/s]
  double omega_tilde0_bound = std::numeric_limits<double>::quiet_NaN();  ///< its certified bound [rad/s]
  double min_ud_norm = std::numeric_limits<double>::quiet_NaN();         ///< [m/s²]
  double min_qtilde0 = std::numeric_limits<double>::quiet_NaN();
  bool violated() const { return verdict.fails(); }
  bool inside() const { return assumptions == verify::Tristate::True; }
};

/// The claim called `name` on `model`: an index into model.claim_names() (the claim set's own claims,
/// then the generic ones), or −1 when the controller's claim set has no such claim.
int claim_index(const verify::CheckedModel& model, const std::string& name);

/// The margin of any claim in its generic form: (threshold − value)/|threshold| for a claim whose larger
/// value is worse, (value − threshold)/|threshold| otherwise; −inf for a failure without a distance (a
/// NaN value); −2^−1074 for a failure whose distance is not negative (a failure by another rule: the
/// flight stopped, a decay envelope left); +inf when not judged. The sign is always the verdict's.
double generic_claim_margin(const verify::ClaimVerdict& c, bool larger_is_worse);

/// Flies `x0` with `sim` (one per thread) and judges claim `claim` (claim_index(model, name)): Kang's own
/// claims by claim_margin, every other claim by generic_claim_margin. Never throws for a flight failure
/// (an exception of the flight is a controller_failure with its message, as fly_run records it).
FalsifyFlight fly_falsify(verify::CheckedSimulator& sim, const sim::InitialStateConfig& x0, int claim);

/// The search objective of a flight. Plain: the margin, counting. Inside-only: the margin if the
/// flight is inside Theorem 2's assumptions (counting); otherwise kOutsidePenalty + the relative
/// excess of ‖ω̃(0)‖ over its bound (capped at kOutsidePenalty; unknown assumptions: 2·kOutsidePenalty),
/// not counting, so an outside flight steers the search towards the region but is never the best.
PointValue falsify_objective(const FalsifyFlight& f, bool inside_only);
/// Larger than any margin an inside flight can have for the default thresholds (‖u_d‖ ≤ ~3g gives
/// (30 − 0.1)/0.1 ≈ 300): outside is always worse than inside.
inline constexpr double kOutsidePenalty = 1e3;

/// Flies a search's points on the thread pool: point u → SearchSpace::at(u) → fly_falsify →
/// falsify_objective. Flights are kept in submission order (flights()[k−1] is evaluation k), so the
/// report's best flight needs no second flight. One Simulator per worker, made by that worker.
class FalsifyEvaluator {
 public:
  /// threads: 0 = default_thread_count(). Throws std::invalid_argument for an unknown claim or a
  /// model without monitors.
  FalsifyEvaluator(std::shared_ptr<const verify::CheckedModel> model, const SamplerParams& sampler, int claim,
                   bool inside_only, unsigned threads);
  /// The evaluator for search().
  BatchEvaluator evaluator();
  const SearchSpace& space() const { return space_; }
  const std::vector<FalsifyFlight>& flights() const { return flights_; }
  unsigned threads() const { return threads_; }

 private:
  std::shared_ptr<const verify::CheckedModel> model_;
  SearchSpace space_;
  int claim_;
  bool inside_only_;
  unsigned threads_;
  std::vector<std::unique_ptr<verify::CheckedSimulator>> sims_;
  std::vector<FalsifyFlight> flights_;
};

}  // namespace quadsim::montecarlo
