// The critical value of one study parameter: where the study's failure probability crosses a level,
// found by bisection whose decisions are sequential Clopper–Pearson tests on common random numbers.
// Derivation and the confidence statement: docs/margin.md.
//
// The question. F(x) = P(a run fails | judged) for the study flown with one config value set to x (a
// claim failing, or a flight not ending ok); over a bracket [a, b], where does F cross the level p?
// Assumed: F monotone on [a, b]. The search checks what the flights can show against it and refuses
// when they show F is not monotone.
//
// Deciding one point x. Fly runs 0, 1, ..., n − 1 — the same run indices at every point, hence the same
// starts and world realisations (common random numbers) — in looks of n₁, 2n₁, 4n₁, ... runs up to
// max_runs. With k failures among m judged runs, at level 1 − β the exact one-sided Clopper–Pearson
// bounds give "below" when U(k, m) < p and "above" when L(k, m) > p; otherwise the next look is flown,
// and after the last look x is "undecided" (F(x) cannot be told from p with max_runs runs).
//
// The confidence statement. β = (1 − c) / (max_points · looks). A decision is wrong only if the bound it
// rests on misses F(x): if F(x) ≤ p, "above" needs L > p ≥ F(x), probability ≤ β at that look (and
// symmetrically). The union bound over the at most max_points · looks looks of a search gives: with
// probability ≥ c every decision of the search is right, whatever the dependence between points and
// looks (common random numbers make them dependent; the union bound does not need independence). Then, if
// F is monotone on [a, b], every x* with F(x*) = p (or where F jumps across p) lies in the final bracket.
//
// The search. Both ends are decided first and must fall on opposite sides (else refused: no crossing, or
// an end undecided); that fixes whether F increases or decreases. `scan` evenly spaced interior points are
// decided next (they find a non-monotone F that bisection would step over). A "below" and an "above"
// point in the wrong order, or two points whose 1 − β intervals are disjoint in the wrong order, refuse:
// F is not monotone there (both facts hold with probability ≥ c). Then bisection (in x, or in log x) of the
// bracket between the nearest "below" and "above" points until its width is at most
// max(abs_tol, rel_tol · |midpoint|). An undecided point stays inside the bracket; the search then halves
// the gaps between the bracket's ends and the undecided points, and stops ("resolution") when those gaps are
// within tolerance: the bracket is then as narrow as max_runs runs per point can make it.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "quadsim/verify/statistics.hpp"

namespace quadsim::montecarlo {

/// How a search is run. Preconditions (std::invalid_argument naming the field otherwise): a < b finite
/// (both > 0 for log_scale), 0 < level < 1, 0 < confidence < 1, rel_tol ≥ 0, abs_tol ≥ 0 and not both 0,
/// first_batch ≥ 1, max_runs ≥ first_batch, 0 ≤ scan ≤ 50, max_points ≥ 2 + scan, grid ≥ 0 finite.
struct MarginOptions {
  double a = 0.0, b = 1.0;         ///< the bracket of the value searched
  bool log_scale = false;          ///< bisect in log x (geometric midpoints); needs a, b > 0
  double level = 0.01;             ///< p: the failure probability whose crossing is sought
  double confidence = 0.95;        ///< c: of the whole search's decisions together
  double rel_tol = 0.1;            ///< stop when hi − lo ≤ max(abs_tol, rel_tol · |(lo + hi)/2|)
  double abs_tol = 0.0;
  std::uint64_t first_batch = 100; ///< runs at a point's first look; each further look doubles them
  std::uint64_t max_runs = 3200;   ///< the last look (rounded up to first_batch · 2^j)
  int scan = 3;                    ///< interior points decided before bisecting, evenly spaced
  int max_points = 0;              ///< points the union bound covers; 0 = default_max_points(options)
  /// > 0: only multiples of grid are flown between the ends (e.g. 1 Hz for controller.rate_hz, whose
  /// periods must fit the duration); the bracket then ends, at best, at adjacent multiples.
  double grid = 0.0;
  const std::atomic<bool>* stop = nullptr;  ///< once true, no further look starts
};

/// The looks per point: 1 + the doublings from first_batch to max_runs.
int margin_looks(const MarginOptions& o);
/// 2 + scan + the bisections a bracket needs to reach the tolerance from the scan's spacing (widths taken
/// at min(|a|, |b|) for rel_tol, the worst case), + 3 for undecided points.
int default_max_points(const MarginOptions& o);

/// What the runs [begin, end) at x gave: how many were judged (a run not judged — a solver failure, a
/// claim without a verdict — is left out of the fraction) and how many of those failed. complete: false
/// when the flights were interrupted (the counts are then not used).
struct MarginCounts {
  std::uint64_t judged = 0, failures = 0;
  bool complete = true;
};
/// Flies runs [begin, end) at value x and counts them. Called for one x with contiguous growing ranges
/// [0, n₁), [n₁, 2n₁), ...; the same run index must mean the same start at every x (common random numbers).
using MarginOracle = std::function<MarginCounts(double x, std::uint64_t begin, std::uint64_t end)>;

/// Where a point fell: its failure probability known below the level, above it, or neither after the last look.
enum class MarginSide { Below, Above, Undecided };
const char* to_string(MarginSide s);  ///< "below", "above", "undecided"

/// One point as it was decided.
struct MarginPoint {
  double x = 0.0;
  std::uint64_t runs = 0, judged = 0, failures = 0;
  verify::Interval bound;  ///< the exact interval at 1 − 2β (each side at 1 − β) of the last look
  MarginSide side = MarginSide::Undecided;
  int looks = 0;
};

/// How a search ended.
enum class MarginStatus {
  Found,        ///< bracket within tolerance
  Resolution,   ///< undecided points inside the bracket: as narrow as max_runs allows
  Budget,       ///< max_points used up before the tolerance was met (the bracket still holds)
  NoCrossing,   ///< both ends on one side, or an end undecided: refused
  NotMonotone,  ///< the flights show F is not monotone: refused
  Interrupted,  ///< `stop` or an incomplete oracle
};
const char* to_string(MarginStatus s);  ///< "found", "resolution", "budget", "no_crossing", "not_monotone", "interrupted"

/// A search: how it ended, the bracket, every point decided, and the error accounting.
struct MarginResult {
  MarginStatus status = MarginStatus::Interrupted;
  std::string reason;        ///< one sentence with the values that decided it
  bool increasing = true;    ///< F below p at a, above at b
  double lo = 0.0, hi = 0.0; ///< the bracket (Found, Resolution, Budget; else the ends searched)
  std::vector<MarginPoint> points;  ///< in the order decided
  std::uint64_t flights = 0;        ///< runs flown over all points
  int max_points = 0;
  double beta = 0.0;                ///< the error of each one-sided bound
  bool bracket_valid() const {
    return status == MarginStatus::Found || status == MarginStatus::Resolution || status == MarginStatus::Budget;
  }
};

/// The search of the file comment. Deterministic given a deterministic oracle.
MarginResult find_margin(const MarginOptions& options, const MarginOracle& oracle);

}  // namespace quadsim::montecarlo
