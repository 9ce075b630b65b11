// Rate refinement of one flight: is a violation the zero-order hold's, or the closed loop's?
//
// Theorem 2 is a statement about the continuous-time closed loop; quadsim flies the controller sampled
// at T = 1/controller.rate_hz with a zero-order hold. As T → 0 the held input tends to the continuous
// law along the flight, so the sampled loop tends to the continuous-time closed loop the theorem is
// about. Flying the same start at rate_hz × 2^k (k = 0..K) with everything else unchanged therefore
// tells the two kinds of violation apart:
//  - one that vanishes as the period shrinks is the hold's (a sampled-data effect): it says nothing
//    against the continuous-time claim;
//  - one that persists with a margin that does not shrink towards 0 is a candidate counterexample of
//    the continuous-time claim (of Theorem 2 itself when the start is inside its assumptions).
// A finite refinement proves neither; the classification is evidence, and "inconclusive" (with its
// reason) says when the pattern is neither (a failed flight, a non-monotone pattern, a margin still
// shrinking).
//
// What the refinement changes, and why nothing else: the claim's threshold and Theorem 2's assumption
// thresholds (δ, q_min) are the config's `checks`, so they are the same at every rate. The assumptions
// *verdict* is the monitor's per flight and can move with the rate: ‖ω̃(0)‖ is the first sample's and the
// desired path's infimum is estimated from the samples, so a start on the region's boundary (path minimum
// within 1e-9 of δ) can be "inside" at 400 Hz and "unknown" at 800 Hz. The controller's discrete
// parts (the torque law's and the transport's period, mode P's backward difference) are built from
// 1/rate_hz by the flight model, so they follow the rate; DT shaping has no rate. Doubling the rate
// keeps the config's rules that link rates valid (simulation.output_rate_hz still divides rate_hz,
// simulation.duration is still a whole number of periods). simulation.max_total_steps, a per-flight
// budget of an integrator restarted every period, is scaled by 2^k so that the budget per period is
// the base rate's (capped at sim::kMaxTotalSteps); without it a budget tight at the base rate would
// turn the refined flights into solver failures.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "quadsim/montecarlo/falsify_flights.hpp"
#include "quadsim/sim/settings.hpp"
#include "quadsim/verify/checks.hpp"

namespace quadsim::montecarlo {

/// The refinement levels K allowed: rates up to rate_hz × 2^6 (the CLI's --refine-rate range).
inline constexpr int kMaxRefinementLevels = 6;
/// The levels `quadsim falsify` refines by default: 400 → 3200 Hz for the default study.
inline constexpr int kDefaultRefinementLevels = 3;

/// How a violation behaves under rate refinement (see the file comment for the why).
enum class RefinementKind {
  SampledData,   ///< "sampled_data": fails at the base rate, holds at the highest rate and at every rate from the first that holds
  Persists,      ///< "persists": fails (same assumptions) at every rate, the highest rate's margin ≤ half the base rate's
  Inconclusive,  ///< "inconclusive": anything else (a non-ok status, not judged, holds at the base rate, non-monotone, shrinking)
};
/// "sampled_data", "persists" or "inconclusive".
const char* to_string(RefinementKind k);

/// One flight of a refinement: the rate it was flown at and what it tells about the claim (status,
/// verdict with value and threshold, margin as claim_margin, assumptions), exactly as falsify records it.
struct RateFlight {
  double rate_hz = 0.0;  ///< controller.rate_hz of this flight [Hz]
  FalsifyFlight flight;
};

/// The classification of a refinement and why.
struct RefinementClass {
  RefinementKind kind = RefinementKind::Inconclusive;
  std::string reason;  ///< one sentence, with the rates and margins that decided it
};

/// The result of refine_rate: the flights in increasing rate order (flights[k] at rate_hz × 2^k) and
/// their classification.
struct RateRefinement {
  int levels = 0;                  ///< K
  std::vector<RateFlight> flights; ///< K + 1 flights (a flight not flown, after `stop`, has status "not_flown")
  RefinementClass result;
  bool complete = true;            ///< false: `stop` cut it short (the kind is then inconclusive)
};

/// Classifies the flights of a refinement, given in increasing rate order (flights[0] the base rate):
///   sampled_data: every verdict judged, the base rate fails, and from the first rate that holds every
///     higher rate holds (so the highest does); a change of the assumptions verdict with the rate is only
///     named in the reason (the violation is gone either way);
///   persists: fails at every rate, the same assumptions verdict at every rate, and
///     margin_K ≤ margin_0 / 2 (the violation is not closer to 0 at the highest rate than half of the base
///     rate's: it does not look like vanishing);
///   Statuses: every flight ends ok, except that the lowest rates may end "diverged" or
///   "controller_failure" with the claim failed by it (a violation with margin −inf; a divergence that
///   vanishes as the period shrinks is the hold's, so it is sampled_data);
///   inconclusive: anything else — fewer than two flights, another status (a solver failure, a flight not
///     flown), a divergence or controller failure above a rate that ended ok, a claim not judged,
///     the base rate holding (nothing to refine), a rate failing above one that holds (non-monotone),
///     fails at every rate with a shrinking margin or with the assumptions verdict changing.
/// Pure: a function of the statuses, verdicts, margins and assumptions.
RefinementClass classify_refinement(const std::vector<RateFlight>& flights);

/// The verdicts by rate in words, consecutive rates with the same outcome grouped, e.g. "fails at 400 Hz,
/// holds at 800, 1600, 3200 Hz"; a non-ok status is named instead of the verdict ("diverged at 1600 Hz"),
/// an unjudged claim is "not judged".
std::string verdict_pattern(const std::vector<RateFlight>& flights);

/// Flies `x0` at controller.rate_hz × 2^k for k = 0..levels with `flight` and `checks` otherwise
/// unchanged (but simulation.max_total_steps × 2^k, see the file comment), judges claim `claim`
/// (verify::kClaimNames) with fly_falsify, and classifies the result with classify_refinement.
/// Deterministic: flight k depends on (flight, checks, x0, claim, k) only, whatever `threads` (0 = the
/// cores; each flight has its own model and simulator, results are stored by index).
/// `stop` (may be null): once true no further flight starts; the result is then incomplete.
/// Preconditions (std::invalid_argument otherwise): a known claim, the Kang controller (the claims
/// monitor), 1 ≤ levels ≤ kMaxRefinementLevels, rate_hz × 2^levels ≤ sim::kMaxControllerRateHz, and
/// `flight` valid as io::parse_config leaves it (output_rate_hz divides rate_hz, whole periods).
/// Throws util::ConfigError as verify::CheckedModel does for gains outside the theorem's assumptions.
RateRefinement refine_rate(const sim::FlightSettings& flight, const verify::ChecksConfig& checks,
                           const sim::InitialStateConfig& x0, const std::string& claim,
                           int levels = kDefaultRefinementLevels, unsigned threads = 1,
                           const std::atomic<bool>* stop = nullptr);

}  // namespace quadsim::montecarlo
