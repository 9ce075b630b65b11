// Exponential decay-rate fit — see include/quadsim/verify/decay_fit.hpp.
#include "quadsim/verify/decay_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quadsim::verify {

bool LogLinearFit::add(double t, double V) {
  if (closed_) return false;
  return add(t, V, V > floor_ ? std::log(V) : 0.0);
}

bool LogLinearFit::add(double t, double V, double log_V) {
  if (closed_) return false;
  if (!(V > floor_) || !std::isfinite(V) || !std::isfinite(t)) {  // also rejects V ≤ 0 (no logarithm)
    closed_ = true;
    return false;
  }
  const double y = log_V;
  if (n_ == 0) t0_ = t;
  t1_ = t;
  // Welford update of means and co-moments: avoids the cancellation of raw Σt², Σty for t far from 0.
  ++n_;
  const double dt = t - mean_t_, dy = y - mean_y_;
  mean_t_ += dt / static_cast<double>(n_);
  mean_y_ += dy / static_cast<double>(n_);
  c_tt_ += dt * (t - mean_t_);
  c_ty_ += dt * (y - mean_y_);
  c_yy_ += dy * (y - mean_y_);
  return true;
}

DecayFit LogLinearFit::result() const {
  DecayFit f;
  f.points = n_;
  f.t_start = t0_;
  f.t_end = t1_;
  f.valid = n_ >= 3 && c_tt_ > 0.0;
  if (!f.valid) return f;
  const double slope = c_ty_ / c_tt_;
  f.rate = -slope;
  f.intercept = mean_y_ - slope * mean_t_;
  f.r_squared = c_yy_ > 0.0 ? std::min(1.0, c_ty_ * c_ty_ / (c_tt_ * c_yy_)) : 1.0;
  return f;
}

DecayFit fit_log_decay(const double* t, const double* V, std::size_t n, double floor) {
  LogLinearFit fit(floor);
  for (std::size_t i = 0; i < n && fit.add(t[i], V[i]); ++i) {
  }
  return fit.result();
}

bool envelope_holds(const double* t, const double* V, std::size_t n, double gamma, double rel_tol,
                    double* worst_ratio) {
  double worst = 0.0;
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) {
    const double bound = V[0] * std::exp(-gamma * (t[i] - t[0]));
    ok = ok && V[i] <= bound * (1.0 + rel_tol);
    const double r = bound > 0.0 ? V[i] / bound : (V[i] > 0.0 ? std::numeric_limits<double>::infinity() : 0.0);
    worst = std::max(worst, r);
  }
  if (worst_ratio) *worst_ratio = worst;
  return ok;
}

}  // namespace quadsim::verify
