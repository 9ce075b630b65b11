// The margin search (montecarlo/margin.hpp; docs/margin.md).
#include "quadsim/montecarlo/margin.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace quadsim::montecarlo {

const char* to_string(MarginSide s) {
  switch (s) {
    case MarginSide::Below: return "below";
    case MarginSide::Above: return "above";
    case MarginSide::Undecided: break;
  }
  return "undecided";
}

const char* to_string(MarginStatus s) {
  switch (s) {
    case MarginStatus::Found: return "found";
    case MarginStatus::Resolution: return "resolution";
    case MarginStatus::Budget: return "budget";
    case MarginStatus::NoCrossing: return "no_crossing";
    case MarginStatus::NotMonotone: return "not_monotone";
    case MarginStatus::Interrupted: break;
  }
  return "interrupted";
}

int margin_looks(const MarginOptions& o) {
  int looks = 1;
  while ((o.first_batch << (looks - 1)) < o.max_runs && looks < 40) ++looks;
  return looks;
}

int default_max_points(const MarginOptions& o) {
  double width = 0.0, tol = 0.0;
  if (o.log_scale) {
    width = std::log(o.b / o.a) / (o.scan + 1);
    tol = o.rel_tol > 0 && o.rel_tol < 2 ? std::log((2 + o.rel_tol) / (2 - o.rel_tol)) : width;
  } else {
    width = (o.b - o.a) / (o.scan + 1);
    tol = std::max(o.abs_tol, o.rel_tol * std::min(std::abs(o.a), std::abs(o.b)));
    // A bracket touching 0 with a relative tolerance only: assume the crossing is not nearer 0 than a
    // tenth of the bracket's larger end.
    if (tol <= 0) tol = o.rel_tol * std::max(std::abs(o.a), std::abs(o.b)) * 0.1;
  }
  const int bisections = width > tol ? static_cast<int>(std::ceil(std::log2(width / tol))) : 0;
  return 2 + o.scan + std::min(bisections, 40) + 3;
}

namespace {

void validate(const MarginOptions& o) {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("find_margin: ") + what);
  };
  need(std::isfinite(o.a) && std::isfinite(o.b) && o.a < o.b, "a < b, both finite");
  need(!o.log_scale || o.a > 0, "log_scale needs a > 0");
  need(o.level > 0 && o.level < 1, "level in (0, 1)");
  need(o.confidence > 0 && o.confidence < 1, "confidence in (0, 1)");
  need(o.rel_tol >= 0 && o.abs_tol >= 0 && (o.rel_tol > 0 || o.abs_tol > 0), "rel_tol, abs_tol >= 0, not both 0");
  need(o.first_batch >= 1 && o.max_runs >= o.first_batch, "1 <= first_batch <= max_runs");
  need(o.scan >= 0 && o.scan <= 50, "scan in [0, 50]");
  need(o.max_points == 0 || o.max_points >= 2 + o.scan, "max_points >= 2 + scan");
  need(std::isfinite(o.grid) && o.grid >= 0, "grid >= 0, finite");
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string interval_text(const MarginPoint& p) {
  return "F(" + num(p.x) + ") in [" + num(p.bound.lo) + ", " + num(p.bound.hi) + "] (" + std::to_string(p.failures) +
         " of " + std::to_string(p.judged) + ")";
}

class Search {
 public:
  Search(const MarginOptions& o, const MarginOracle& f) : o_(o), f_(f), looks_(margin_looks(o)) {
    r_.max_points = o.max_points > 0 ? o.max_points : default_max_points(o);
    r_.beta = (1.0 - o.confidence) / (double(r_.max_points) * looks_);
    r_.lo = o.a;
    r_.hi = o.b;
  }
  MarginResult run();

 private:
  bool decide(double x);  // false: interrupted
  bool monotone();        // false: refused (status and reason set)
  bool below_side_left(double x, double y) const { return r_.increasing ? x < y : x > y; }
  void update_bracket();
  double mid(double u, double v) const { return on_grid(o_.log_scale ? std::sqrt(u * v) : 0.5 * (u + v)); }
  double on_grid(double x) const { return o_.grid > 0 ? o_.grid * std::round(x / o_.grid) : x; }
  bool inside(double x, double u, double v) const { return x > u && x < v; }
  double width(double u, double v) const { return o_.log_scale ? std::log(v / u) : v - u; }
  double tolerance() const { return std::max(o_.abs_tol, o_.rel_tol * std::abs(0.5 * (r_.lo + r_.hi))); }
  bool next_point(double& x);  // false: nothing left to narrow (status set)
  MarginResult stop(MarginStatus s, std::string why) {
    r_.status = s;
    r_.reason = std::move(why);
    return r_;
  }

  const MarginOptions& o_;
  const MarginOracle& f_;
  int looks_;
  MarginResult r_;
};

bool Search::decide(double x) {
  MarginPoint p;
  p.x = x;
  for (int j = 0; j < looks_; ++j) {
    if (o_.stop && o_.stop->load()) return false;
    const std::uint64_t end = o_.first_batch << j;  // the last look is first_batch · 2^(looks−1) ≥ max_runs
    const MarginCounts c = f_(x, p.runs, end);
    if (!c.complete) return false;
    r_.flights += end - p.runs;
    p.runs = end;
    p.judged += c.judged;
    p.failures += c.failures;
    p.looks = j + 1;
    p.bound = verify::clopper_pearson(p.failures, p.judged, 1.0 - 2.0 * r_.beta);
    if (p.judged > 0 && p.bound.hi < o_.level) p.side = MarginSide::Below;
    if (p.judged > 0 && p.bound.lo > o_.level) p.side = MarginSide::Above;
    if (p.side != MarginSide::Undecided) break;
  }
  r_.points.push_back(p);
  return true;
}

// Two points whose intervals are disjoint in the wrong order show F is not monotone.
bool Search::monotone() {
  for (const MarginPoint& p : r_.points)
    for (const MarginPoint& q : r_.points)
      if (below_side_left(p.x, q.x) && p.bound.lo > q.bound.hi) {
        stop(MarginStatus::NotMonotone, "the failure fraction is not monotone: " + interval_text(p) + " but " +
                                            interval_text(q) + " (each interval at 1 - " + num(r_.beta) + ")");
        return false;
      }
  return true;
}

// The bracket: the "below" point nearest the "above" side and the "above" point nearest the "below" side.
void Search::update_bracket() {
  double xb = r_.increasing ? o_.a : o_.b, xa = r_.increasing ? o_.b : o_.a;
  for (const MarginPoint& p : r_.points) {
    if (p.side == MarginSide::Below && below_side_left(xb, p.x)) xb = p.x;
    if (p.side == MarginSide::Above && below_side_left(p.x, xa)) xa = p.x;
  }
  r_.lo = std::min(xb, xa);
  r_.hi = std::max(xb, xa);
}

bool Search::next_point(double& x) {
  std::vector<double> u;
  for (const MarginPoint& p : r_.points)
    if (p.side == MarginSide::Undecided && inside(p.x, r_.lo, r_.hi)) u.push_back(p.x);
  if (u.empty()) {
    x = mid(r_.lo, r_.hi);
    if (inside(x, r_.lo, r_.hi)) return true;
    stop(MarginStatus::Found, "the bracket's ends are adjacent multiples of the grid " + num(o_.grid));
    return false;
  }
  std::sort(u.begin(), u.end());
  // Halve the wider of the gaps between the bracket's ends and the undecided points (a gap with no
  // multiple of the grid inside counts as closed).
  const double xl = mid(r_.lo, u.front()), xr = mid(u.back(), r_.hi);
  const double left = inside(xl, r_.lo, u.front()) ? width(r_.lo, u.front()) : 0.0;
  const double right = inside(xr, u.back(), r_.hi) ? width(u.back(), r_.hi) : 0.0;
  const double half_tol = o_.log_scale ? width(r_.lo, r_.lo + 0.5 * tolerance()) : 0.5 * tolerance();
  if (std::max(left, right) <= half_tol) {
    stop(MarginStatus::Resolution, "F cannot be told from the level at " + std::to_string(u.size()) +
                                       " point(s) inside the bracket with " + std::to_string(o_.max_runs) +
                                       " runs each; the bracket is as narrow as that allows");
    return false;
  }
  x = left >= right ? xl : xr;
  return true;
}

MarginResult Search::run() {
  const char* interrupted = "interrupted before the search ended";
  if (!decide(o_.a) || !decide(o_.b)) return stop(MarginStatus::Interrupted, interrupted);
  const MarginPoint &pa = r_.points[0], &pb = r_.points[1];
  if (pa.side == MarginSide::Undecided || pb.side == MarginSide::Undecided || pa.side == pb.side)
    return stop(MarginStatus::NoCrossing, "the ends must fall on opposite sides of the level: " + interval_text(pa) +
                                              " is " + to_string(pa.side) + ", " + interval_text(pb) + " is " +
                                              to_string(pb.side));
  r_.increasing = pa.side == MarginSide::Below;
  for (int i = 1; i <= o_.scan; ++i) {
    const double t = double(i) / (o_.scan + 1);
    const double x = on_grid(o_.log_scale ? std::exp(std::log(o_.a) + t * std::log(o_.b / o_.a)) : o_.a + t * (o_.b - o_.a));
    if (!inside(x, o_.a, o_.b)) continue;
    bool seen = false;
    for (const MarginPoint& p : r_.points) seen |= p.x == x;
    if (seen) continue;
    if (!decide(x)) return stop(MarginStatus::Interrupted, interrupted);
    if (!monotone()) return r_;
  }
  update_bracket();
  while (true) {
    if (r_.hi - r_.lo <= tolerance())
      return stop(MarginStatus::Found, "the bracket is within max(abs_tol, rel_tol x its midpoint) = " + num(tolerance()));
    if (int(r_.points.size()) >= r_.max_points)
      return stop(MarginStatus::Budget, "all " + std::to_string(r_.max_points) +
                                            " points the confidence statement covers are used; the bracket still holds");
    double x = 0.0;
    if (!next_point(x)) return r_;
    if (!decide(x)) return stop(MarginStatus::Interrupted, interrupted);
    if (!monotone()) return r_;
    update_bracket();
  }
}

}  // namespace

MarginResult find_margin(const MarginOptions& options, const MarginOracle& oracle) {
  validate(options);
  return Search(options, oracle).run();
}

}  // namespace quadsim::montecarlo
