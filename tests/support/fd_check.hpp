// Finite-difference check of DesiredSignals derivatives, shared by the reference and DT-shaping tests.
#pragma once

#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>

#include "quadsim/control/reference.hpp"

namespace quadsim::testing {

// Central difference (y(t+h) − y(t−h))/(2h) of each lower derivative against the analytic next one.
// Error model for a signal of amplitude X and time scale T (|y⁽ᵏ⁾| ≲ X/T^k), h = 1e-5 T:
// truncation h²/6 |y'''| ≈ 2e-11 X/T^k, round-off ≈ ε |y|/h ≈ 2e-11 (|y|/X) X/T^k. Both are < 1e-9 of
// the scale, so the 1e-6 tolerance has ample margin while any sign or factor error is O(1).
template <class F>
void check_derivatives(const F& f, double t, double X, double T) {
  const double h = 1e-5 * T, tol = 1e-6;
  const control::DesiredSignals p = f(t + h), m = f(t - h), c = f(t);
  auto cmp = [&](const Eigen::Vector3d& yp, const Eigen::Vector3d& ym, const Eigen::Vector3d& dy, int k, const char* name) {
    const Eigen::Vector3d fd = (yp - ym) / (2 * h);
    const double scale = std::max(dy.norm(), X / std::pow(T, k));
    INFO(name << " at t = " << t << ": analytic " << dy.transpose() << ", FD " << fd.transpose());
    CHECK((fd - dy).norm() <= tol * scale);
  };
  cmp(p.x, m.x, c.v, 1, "v");
  cmp(p.v, m.v, c.a, 2, "a");
  cmp(p.a, m.a, c.j, 3, "j");
  cmp(p.j, m.j, c.s, 4, "s");
  auto cmp1 = [&](double yp, double ym, double dy, const char* name) {
    const double fd = (yp - ym) / (2 * h);
    INFO(name << " at t = " << t << ": analytic " << dy << ", FD " << fd);
    CHECK(std::abs(fd - dy) <= tol * std::max(std::abs(dy), 1.0 / T));
  };
  cmp1(p.psi, m.psi, c.psi_dot, "psi_dot");
  cmp1(p.psi_dot, m.psi_dot, c.psi_ddot, "psi_ddot");
}

}  // namespace quadsim::testing
