// KangMonitor and lyapunov_value on synthetic diagnostics, against numbers computed by hand (issue 14):
// no flight is simulated, so each verdict rule is reached directly and its value checked.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "quadsim/verify/monitor.hpp"

using namespace quadsim;
using verify::FlightEnd;
using verify::Outcome;

namespace {

/// The paper's simulation gains (Table IV) on the Table I vehicle: the gain condition holds, γ > 0.
verify::KangClaimsSetup setup_for_tests() {
  verify::KangGains g;
  g.K_v = Eigen::Vector3d::Constant(2.5);
  g.K_x = Eigen::Vector3d::Constant(4.0);
  g.k_q = 1.9684;
  g.lambda_q = 0.125;
  g.lambda_u = 0.3426;
  g.K_omega = Eigen::Vector3d::Constant(0.2263);
  g.inertia = Eigen::Vector3d(0.0181, 0.0181, 0.0362);
  verify::KangClaimsSetup s;
  s.certificate = verify::certify(g);
  s.inertia = g.inertia;
  s.k_q = g.k_q;
  s.dt_shaping = s.theory_law = s.ideal_actuator = s.smooth_reference = true;
  s.P.topLeftCorner(6, 6) = s.certificate.P;
  return s;
}

/// A hover sample whose V is exactly `V` (all of it in the ω̃_r term: ½ I_xx w², e = 0, q̃ = 1).
control::KangDiagnostics sample_with_V(const verify::KangClaimsSetup& s, double V, double ud_norm = 9.806, double qtilde0 = 1.0) {
  control::KangDiagnostics d;
  d.has_law = true;
  d.e_dim = 6;
  d.ud_norm = ud_norm;
  d.a_d_W.setZero();
  const double w = std::sqrt(2.0 * V / s.inertia.x());
  d.w_tilde_r_B = Eigen::Vector3d(w, 0, 0);
  d.w_tilde_B = Eigen::Vector3d::Zero();
  // q̃0 below 1 adds 2 k_q (1 − q̃0) to V; callers that set it account for it.
  d.q_tilde = math::quat(qtilde0, std::sqrt(std::max(0.0, 1.0 - qtilde0 * qtilde0)), 0, 0);
  return d;
}

/// Feeds V(t) = V0 e^{−rate t} at 400 Hz for `duration` seconds.
verify::KangMonitor decaying(const verify::KangClaimsSetup& s, double V0, double rate, double duration) {
  verify::KangMonitor m(s);
  const double T = 1.0 / 400;
  for (long k = 0; k * T <= duration + 1e-12; ++k) m.observe(k * T, sample_with_V(s, V0 * std::exp(-rate * k * T)));
  return m;
}

/// Brute force: max over every sign pattern δ_i = ±ε of the least-squares slope of δ on t_i = i h.
double brute_force_slope_bound(int n, double h, double eps) {
  double tbar = 0, stt = 0, best = 0;
  for (int i = 0; i < n; ++i) tbar += i * h / n;
  for (int i = 0; i < n; ++i) stt += (i * h - tbar) * (i * h - tbar);
  for (int mask = 0; mask < (1 << n); ++mask) {
    double sty = 0;
    for (int i = 0; i < n; ++i) sty += (i * h - tbar) * ((mask >> i & 1) ? eps : -eps);
    best = std::max(best, std::abs(sty / stt));
  }
  return best;
}

}  // namespace

SCENARIO("lyapunov_value is V of (34) for hand-computed diagnostics", "[verify][monitor]") {
  verify::KangClaimsSetup s;
  s.inertia = Eigen::Vector3d(0.02, 0.03, 0.04);
  s.k_q = 2.0;
  GIVEN("velocity mode (e of dimension 6) with P = diag(1..6)") {
    for (int i = 0; i < 6; ++i) s.P(i, i) = i + 1;
    control::KangDiagnostics d;
    d.e_dim = 6;
    d.w_tilde_r_B = Eigen::Vector3d(1, 2, 3);
    d.q_tilde = math::quat(0.8, 0.6, 0, 0);
    d.e(0) = 1;
    d.e(5) = 2;
    // ½(0.02·1 + 0.03·4 + 0.04·9) + 2·2·(1 − 0.8) + (1·1 + 6·4) = 0.25 + 0.8 + 25
    THEN("V = 26.05") { CHECK(verify::lyapunov_value(s, d) == Approx(26.05).epsilon(1e-14)); }
    AND_WHEN("q̃ is replaced by −q̃ (the same rotation before the sign rule)") {
      d.q_tilde = math::quat(-0.8, -0.6, 0, 0);
      THEN("V counts 1 − q̃0 = 1.8: the sign rule is what keeps q̃0 ≥ 0 (D7)") {
        CHECK(verify::lyapunov_value(s, d) == Approx(0.25 + 2 * 2 * 1.8 + 25).epsilon(1e-14));
      }
    }
  }
  GIVEN("position mode (dimension 9) with an off-diagonal P entry") {
    s.P.setIdentity();
    s.P(0, 8) = s.P(8, 0) = 0.5;
    control::KangDiagnostics d;
    d.e_dim = 9;
    d.e(0) = 1;
    d.e(8) = 2;
    // eᵀPe = 1 + 4 + 2·0.5·1·2 = 7; ω̃_r = 0, q̃ = 1
    THEN("V = 7") { CHECK(verify::lyapunov_value(s, d) == Approx(7.0).epsilon(1e-14)); }
  }
}

SCENARIO("decay_rate_uncertainty is the worst-case slope change of a bounded ripple", "[verify][monitor]") {
  for (int n : {3, 4, 5, 8, 11}) {
    INFO("n = " << n);
    const double h = 0.0025, eps = 0.01;
    CHECK(verify::decay_rate_uncertainty(n, (n - 1) * h, eps) == Approx(brute_force_slope_bound(n, h, eps)).epsilon(1e-12));
  }
  CHECK(std::isinf(verify::decay_rate_uncertainty(2, 1.0, 0.01)));
  // Large n: → 3ε/W (the continuous limit).
  CHECK(verify::decay_rate_uncertainty(4001, 10.0, 0.01) == Approx(3 * 0.01 / 10.0).epsilon(1e-3));
}

SCENARIO("KangMonitor judges the decay claim only on decisive evidence", "[verify][monitor]") {
  const verify::KangClaimsSetup s = setup_for_tests();
  const double floor = s.checks.lyapunov_floor, gmin = s.checks.min_decay_rate;
  GIVEN("V decaying exactly at 2 1/s from 0.1") {
    verify::KangMonitor m = decaying(s, 0.1, 2.0, 10.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("the fitted rate is 2, the fit stops at the floor, and the claim holds") {
      CHECK(r.fit.rate == Approx(2.0).epsilon(1e-9));
      CHECK(r.fit.t_end == Approx(std::log(0.1 / floor) / 2.0).margin(1.0 / 400));
      CHECK(r.exponential_decay().outcome == Outcome::Holds);
      CHECK(r.exponential_decay().value == Approx(2.0).epsilon(1e-9));
      CHECK(r.V_peak == Approx(0.1));
      CHECK(r.t_peak == 0.0);
      // K from V(0) with the certified γ: max V e^{γt}/V0 = 1 at t = 0 since 2 > γ.
      CHECK(r.envelope_checked);
      CHECK(r.envelope_worst_ratio == Approx(1.0));
      CHECK(r.lyapunov_nonincreasing().holds());
    }
  }
  GIVEN("V decaying at 0.01 1/s (below min_decay_rate) over 10 s") {
    verify::KangMonitor m = decaying(s, 0.1, 0.01, 10.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("the rate is decisively too slow: the claim fails") {
      CHECK(r.fit.rate == Approx(0.01).epsilon(1e-6));
      CHECK(r.fit_uncertainty < gmin - 0.01);
      CHECK(r.exponential_decay().outcome == Outcome::Fails);
    }
  }
  GIVEN("V lifted just over the floor for three samples (issue 14 case 1: a DT start from rest)") {
    verify::KangMonitor m(s);
    const double V[] = {8e-32, 1.0003e-6, 1.00025e-6, 1.0001e-6, 0.9e-6, 0.5e-6};
    for (int k = 0; k < 6; ++k) m.observe(k / 400.0, sample_with_V(s, V[k]));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("a 3-point, 5 ms fit cannot decide: not judged, never a failure") {
      CHECK(r.fit.points == 3);
      CHECK(r.fit_uncertainty > 1.0);
      CHECK(r.exponential_decay().outcome == Outcome::NotJudged);
      CHECK(std::string(r.exponential_decay().reason).find("inconclusive") != std::string::npos);
      // V(0) is below the floor: K from V(0) is undefined, not a huge number.
      CHECK_FALSE(r.envelope_checked);
      CHECK(std::isnan(r.envelope_worst_ratio));
    }
  }
  GIVEN("V flat at its peak for 60 s, then a fast drop (rate fine overall, envelope violated)") {
    verify::KangMonitor m(s);
    const double T = 1.0 / 400;
    long k = 0;
    for (; k * T < 60.0; ++k) m.observe(k * T, sample_with_V(s, 0.1));
    for (long j = 0; j < 4000; ++j, ++k) m.observe(k * T, sample_with_V(s, 0.1 * std::exp(-5.0 * j * T)));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("the envelope V <= C V_peak exp(-γ_min (t - t_peak)) fails: 60 s x 0.05 1/s > ln 10") {
      CHECK(r.envelope_log_excess > std::log(s.checks.decay_envelope_factor));
      CHECK(r.exponential_decay().outcome == Outcome::Fails);
      CHECK(std::string(r.exponential_decay().reason).find("decay_envelope_factor") != std::string::npos);
    }
  }
  GIVEN("V that never exceeds the floor") {
    verify::KangMonitor m = decaying(s, 1e-9, 1.0, 1.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("nothing to decay: decay and monotonicity are not judged, not vacuously holding") {
      CHECK(r.exponential_decay().outcome == Outcome::NotJudged);
      CHECK(r.lyapunov_nonincreasing().outcome == Outcome::NotJudged);
      CHECK(r.ud_bounded_away_from_zero().holds());
      CHECK_FALSE(r.all_claims_hold());
      CHECK_FALSE(r.any_theorem2_claim_fails());
    }
  }
}

SCENARIO("KangMonitor judges ‖u_d‖, q̃0, V's rises and convergence against hand-set values", "[verify][monitor]") {
  const verify::KangClaimsSetup s = setup_for_tests();
  GIVEN("a flight whose ‖u_d‖ dips to 0.05 at t = 0.5 s and whose V rises by 2 % once") {
    verify::KangMonitor m(s);
    for (int k = 0; k <= 400; ++k) {
      const double t = k / 400.0;
      double V = 0.1 * std::exp(-t);
      if (k == 100) V *= 1.02 * std::exp(1.0 / 400);  // 2 % above the previous sample
      m.observe(t, sample_with_V(s, V, k == 200 ? 0.05 : 9.0));
    }
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0.002, 0.001, 0.5, 0.001);
    THEN("‖u_d‖'s claim fails with the dip as its value and time") {
      CHECK(r.ud_bounded_away_from_zero().outcome == Outcome::Fails);
      CHECK(r.ud_bounded_away_from_zero().value == 0.05);
      CHECK(r.ud_bounded_away_from_zero().threshold == s.checks.min_ud_norm);
      CHECK(r.t_min_ud_norm == 0.5);
      CHECK(r.qtilde0_bounded_away_from_zero().holds());
      CHECK(r.min_qtilde0 == 1.0);
    }
    THEN("the rise of V is measured (2 %) and fails the 1 % tolerance") {
      CHECK(r.max_relative_increase == Approx(0.02).epsilon(1e-9));
      CHECK(r.t_max_relative_increase == 0.25);
      CHECK(r.lyapunov_nonincreasing().outcome == Outcome::Fails);
    }
    THEN("convergence holds and reports its largest normalised error (attitude: 0.5 of 1 deg)") {
      CHECK(r.converged().holds());
      CHECK(std::string(r.converged_quantity) == "attitude_error_deg");
      CHECK(r.converged().value == 0.5);
      CHECK(r.converged_ratio == Approx(0.5));
    }
  }
  GIVEN("a flight that ends with a 3 deg attitude error and small position error") {
    verify::KangMonitor m = decaying(s, 0.1, 2.0, 2.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0.001, 0.001, 3.0, 0.001);
    THEN("converged fails and names the attitude error, not the position error") {
      CHECK(r.converged().outcome == Outcome::Fails);
      CHECK(std::string(r.converged_quantity) == "attitude_error_deg");
      CHECK(r.converged().value == 3.0);
      CHECK(r.converged().threshold == s.checks.converged_attitude_deg);
    }
  }
  GIVEN("a q̃0 dip to 0.02") {
    verify::KangMonitor m(s);
    m.observe(0.0, sample_with_V(s, 0.1));
    m.observe(0.0025, sample_with_V(s, 0.1, 9.0, 0.02));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("q̃0's claim fails with value 0.02") {
      CHECK(r.qtilde0_bounded_away_from_zero().outcome == Outcome::Fails);
      CHECK(r.min_qtilde0 == Approx(0.02));
      CHECK(r.t_min_qtilde0 == 0.0025);
    }
  }
}

SCENARIO("How a flight ends decides what can be judged", "[verify][monitor]") {
  const verify::KangClaimsSetup s = setup_for_tests();
  GIVEN("a solver failure") {
    verify::KangMonitor m = decaying(s, 0.1, 2.0, 1.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::SolverFailure, 0, 0, 0, 0);
    THEN("no claim is judged, none fails") {
      for (const verify::Verdict& v : r.claims) {
        CHECK(v.outcome == Outcome::NotJudged);
        CHECK(std::string(v.reason).find("solver_failure") != std::string::npos);
      }
      CHECK_FALSE(r.any_theorem2_claim_fails());
    }
  }
  GIVEN("a flight that diverged after samples with healthy ‖u_d‖ and q̃0") {
    verify::KangMonitor m = decaying(s, 0.1, -1.0, 1.0);  // V growing
    const verify::KangClaimsResult r = m.finish(FlightEnd::Diverged, 1e5, 1e3, 90, 1e4);
    THEN("it fails convergence and decay; ‖u_d‖ and q̃0 are judged on the samples flown") {
      CHECK(r.converged().outcome == Outcome::Fails);
      CHECK(r.exponential_decay().outcome == Outcome::Fails);
      CHECK(std::string(r.exponential_decay().reason) == "flight diverged");
      CHECK(r.ud_bounded_away_from_zero().holds());
      CHECK(r.qtilde0_bounded_away_from_zero().holds());
    }
  }
  GIVEN("a controller failure (‖u_d‖ below 1e-9) after one sample") {
    verify::KangMonitor m(s);
    m.observe(0.0, sample_with_V(s, 0.1));
    m.observe_controller_failure(0.0025, 1e-12);
    const verify::KangClaimsResult r = m.finish(FlightEnd::ControllerFailure, 0, 0, 0, 0);
    THEN("‖u_d‖'s claim fails with the failing sample's value") {
      CHECK(r.ud_bounded_away_from_zero().outcome == Outcome::Fails);
      CHECK(r.min_ud_norm == 1e-12);
      CHECK(r.converged().outcome == Outcome::Fails);
    }
  }
  GIVEN("a flight that ended before its first sample") {
    verify::KangMonitor m(s);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Diverged, 0, 0, 0, 0);
    THEN("‖ω̃(0)‖ ≤ bound is unknown, so the run is not inside, and ‖u_d‖, q̃0 are not judged") {
      CHECK(r.assume_omega == verify::Tristate::Unknown);
      CHECK(r.assumptions == verify::Tristate::Unknown);
      CHECK_FALSE(r.assumptions_hold());
      CHECK(r.ud_bounded_away_from_zero().outcome == Outcome::NotJudged);
      CHECK(r.qtilde0_bounded_away_from_zero().outcome == Outcome::NotJudged);
    }
  }
  GIVEN("a healthy flight with ω̃(0) = 0") {
    verify::KangMonitor m = decaying(s, 0.1, 2.0, 1.0);
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("it is inside, with the certificate's bound for δ = 0.1, q_min = 0.05 at u_min = g") {
      CHECK(r.assumptions_hold());
      CHECK(r.omega_tilde0_bound == Approx(verify::omega_tilde_bound(s.certificate, 9.806, 0.1, 0.05)));
    }
  }
}

SCENARIO("KangMonitor fails the decay claim of a V that grows to the end (docs/verdicts_decay_growth.md)",
         "[verify][monitor]") {
  const verify::KangClaimsSetup s = setup_for_tests();
  const double T = 1.0 / 400;
  GIVEN("V rising from 0.1 at 0.5 1/s to the last of 4000 samples") {
    verify::KangMonitor m(s);
    for (long k = 0; k < 4000; ++k) m.observe(k * T, sample_with_V(s, 0.1 * std::exp(0.5 * k * T)));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("the peak is the last sample, the window holds 1 point, and the claim fails for growth") {
      CHECK(r.t_peak == Approx(3999 * T));
      CHECK(r.fit.points == 1);
      CHECK(r.increases == 3999);
      REQUIRE(r.exponential_decay().outcome == Outcome::Fails);
      CHECK(std::string(r.exponential_decay().reason).find("grows to the end") != std::string::npos);
      CHECK(r.any_theorem2_claim_fails());
    }
  }
  GIVEN("V rising to its peak at the second-to-last sample, the last one a little lower (2 points from the peak)") {
    verify::KangMonitor m(s);
    for (long k = 0; k < 400; ++k) m.observe(k * T, sample_with_V(s, 0.1 + 0.001 * k));
    m.observe(400 * T, sample_with_V(s, 0.1 + 0.001 * 398.5));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("still growth to the end: fails") {
      CHECK(r.fit.points == 2);
      CHECK(r.exponential_decay().outcome == Outcome::Fails);
    }
  }
  GIVEN("negative control: V dips and returns to its start at the end, within the hold's 1 % (V(end) = 1.005 V(0))") {
    verify::KangMonitor m(s);
    for (long k = 0; k < 100; ++k) m.observe(k * T, sample_with_V(s, 0.1 * (1.0 - 0.5 * std::sin(math::kPi * k / 100.0))));
    m.observe(100 * T, sample_with_V(s, 0.1005));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("the peak is the last sample but V did not grow beyond the hold's rise: not judged, as before") {
      CHECK(r.t_peak == Approx(100 * T));
      CHECK(r.fit.points == 1);
      CHECK(r.exponential_decay().outcome == Outcome::NotJudged);
      CHECK(std::string(r.exponential_decay().reason).find("fit window too short") != std::string::npos);
    }
  }
  GIVEN("negative control: the window is short because V fell below the floor after its peak, then rose above it") {
    verify::KangMonitor m(s);
    const double V[] = {1e-32, 3e-6, 0.5e-6, 2e-6};
    for (int k = 0; k < 4; ++k) m.observe(k * T, sample_with_V(s, V[k]));
    const verify::KangClaimsResult r = m.finish(FlightEnd::Ok, 0, 0, 0, 0);
    THEN("not growth to the end (the fit closed at the floor): not judged") {
      CHECK(r.fit.points == 1);
      CHECK(r.V_final > r.V0 * 1.01);  // the last value alone would look like growth
      CHECK(r.exponential_decay().outcome == Outcome::NotJudged);
      CHECK(std::string(r.exponential_decay().reason).find("fit window too short") != std::string::npos);
    }
  }
}
