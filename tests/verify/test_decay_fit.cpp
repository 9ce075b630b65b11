// Decay-fit tests: known rates with deterministic noise, the floor rule, streaming = batch, the envelope check.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "quadsim/verify/decay_fit.hpp"

using namespace quadsim::verify;

namespace {

// Deterministic uniform [−1, 1].
struct Lcg {
  std::uint64_t s;
  double operator()() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(s >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  }
};

struct Trace {
  std::vector<double> t, V;
};

Trace exp_trace(double V0, double rate, double t0, double t1, double dt, double noise, std::uint64_t seed = 1) {
  Trace tr;
  Lcg rnd{seed};
  for (double t = t0; t <= t1 + 1e-12; t += dt) {
    tr.t.push_back(t);
    tr.V.push_back(V0 * std::exp(-rate * (t - t0)) * (1.0 + noise * rnd()));
  }
  return tr;
}

}  // namespace

SCENARIO("The log-linear fit recovers a known decay rate", "[verify][decay_fit]") {
  GIVEN("V = 3 e^{−2.5t}(1 + 0.01·noise) on [0, 4]") {
    const Trace tr = exp_trace(3.0, 2.5, 0.0, 4.0, 0.01, 0.01);
    const DecayFit f = fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), 0.0);
    THEN("rate within 1 %, intercept ≈ ln 3, r² > 0.99, all points used") {
      REQUIRE(f.valid);
      CHECK(f.rate == Approx(2.5).epsilon(0.01));
      CHECK(f.intercept == Approx(std::log(3.0)).margin(0.01));
      CHECK(f.r_squared > 0.99);
      CHECK(f.points == tr.t.size());
      CHECK(f.t_start == 0.0);
      CHECK(f.t_end == Approx(4.0));
    }
  }
  GIVEN("an exact exponential far from t = 0 (t ∈ [1e6, 1e6 + 2])") {
    const Trace tr = exp_trace(1e-3, 0.7, 1e6, 1e6 + 2.0, 0.005, 0.0);
    const DecayFit f = fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), 0.0);
    THEN("the running-moment form keeps the slope accurate") {
      CHECK(f.rate == Approx(0.7).epsilon(1e-6));
      CHECK(f.r_squared == Approx(1.0).epsilon(1e-9));
    }
  }
  GIVEN("a growing V") {
    const Trace tr = exp_trace(1.0, -0.5, 0.0, 1.0, 0.1, 0.0);
    CHECK(fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), 0.0).rate == Approx(-0.5));
  }
  GIVEN("pure noise around a constant") {
    const Trace tr = exp_trace(1.0, 0.0, 0.0, 10.0, 0.01, 0.05);
    const DecayFit f = fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), 0.0);
    THEN("r² is small") { CHECK(f.r_squared < 0.1); }
  }
}

SCENARIO("Only the contiguous leading segment above the floor is fitted", "[verify][decay_fit]") {
  GIVEN("V = e^{−t} on [0, 10] and floor e^{−5}, followed by a later excursion above the floor") {
    Trace tr = exp_trace(1.0, 1.0, 0.0, 10.0, 0.1, 0.0);
    for (std::size_t i = 0; i < tr.t.size(); ++i)
      if (tr.t[i] > 8.0) tr.V[i] = 1.0;  // re-crossing: must be ignored
    const DecayFit f = fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), std::exp(-5.05));
    THEN("the fit stops at the first V ≤ floor (t = 5.1) and the rate is exact") {
      CHECK(f.points == 51);  // t = 0.0 … 5.0
      CHECK(f.t_end == Approx(5.0));
      CHECK(f.rate == Approx(1.0).epsilon(1e-9));
    }
  }
  GIVEN("V hitting 0 (no logarithm) with floor 0") {
    const std::vector<double> t{0, 1, 2, 3, 4}, V{1.0, 0.5, 0.25, 0.0, 0.1};
    const DecayFit f = fit_log_decay(t.data(), V.data(), t.size(), 0.0);
    CHECK(f.points == 3);
    CHECK(f.valid);
    CHECK(f.rate == Approx(std::log(2.0)));
  }
  GIVEN("fewer than 3 usable points") {
    const std::vector<double> t{0, 1, 2}, V{1.0, 0.5, 1e-9};
    const DecayFit f = fit_log_decay(t.data(), V.data(), t.size(), 1e-6);
    CHECK(f.points == 2);
    CHECK_FALSE(f.valid);
    CHECK_FALSE(fit_log_decay(t.data(), V.data(), 0, 0.0).valid);
  }
}

SCENARIO("Streaming accumulation equals the batch fit", "[verify][decay_fit]") {
  const Trace tr = exp_trace(2.0, 1.3, 0.5, 3.0, 0.01, 0.02, 9);
  LogLinearFit acc(1e-3);
  for (std::size_t i = 0; i < tr.t.size(); ++i) CHECK(acc.add(tr.t[i], tr.V[i]));
  CHECK_FALSE(acc.closed());
  CHECK_FALSE(acc.add(4.0, 1e-4));  // below the floor: closes
  CHECK(acc.closed());
  CHECK_FALSE(acc.add(4.1, 1.0));   // stays closed
  const DecayFit s = acc.result();
  const DecayFit b = fit_log_decay(tr.t.data(), tr.V.data(), tr.t.size(), 1e-3);
  CHECK(s.points == b.points);
  CHECK(s.rate == Approx(b.rate).epsilon(1e-12));
  CHECK(s.intercept == Approx(b.intercept).epsilon(1e-12));
  CHECK(s.r_squared == Approx(b.r_squared).epsilon(1e-12));
  // The overload taking the caller's ln V (the monitor's path) gives the same fit exactly, closes alike.
  LogLinearFit with_log(1e-3);
  for (std::size_t i = 0; i < tr.t.size(); ++i) CHECK(with_log.add(tr.t[i], tr.V[i], std::log(tr.V[i])));
  CHECK_FALSE(with_log.add(4.0, 1e-4, std::log(1e-4)));
  CHECK(with_log.closed());
  const DecayFit w = with_log.result();
  CHECK(w.points == s.points);
  CHECK(w.rate == s.rate);
  CHECK(w.intercept == s.intercept);
  CHECK(w.r_squared == s.r_squared);
  // Against the textbook normal equations (independent formula).
  double St = 0, Sy = 0, Stt = 0, Sty = 0;
  const double n = static_cast<double>(tr.t.size());
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    const double y = std::log(tr.V[i]);
    St += tr.t[i];
    Sy += y;
    Stt += tr.t[i] * tr.t[i];
    Sty += tr.t[i] * y;
  }
  const double slope = (n * Sty - St * Sy) / (n * Stt - St * St);
  CHECK(s.rate == Approx(-slope).epsilon(1e-9));
  CHECK(s.intercept == Approx((Sy - slope * St) / n).epsilon(1e-9));
}

SCENARIO("The envelope check V(t) ≤ V(t0) e^{−γ(t−t0)}(1 + tol)", "[verify][decay_fit]") {
  const Trace tr = exp_trace(5.0, 2.0, 1.0, 3.0, 0.01, 0.0);
  double worst = -1.0;
  GIVEN("γ below the true rate") {
    CHECK(envelope_holds(tr.t.data(), tr.V.data(), tr.t.size(), 1.9, 0.0, &worst));
    CHECK(worst == Approx(1.0));  // attained at t0
  }
  GIVEN("γ above the true rate") {
    CHECK_FALSE(envelope_holds(tr.t.data(), tr.V.data(), tr.t.size(), 2.1, 0.0, &worst));
    CHECK(worst == Approx(std::exp(0.1 * 2.0)).epsilon(1e-9));  // at t_end: e^{(γ − rate)(t − t0)}
    CHECK(envelope_holds(tr.t.data(), tr.V.data(), tr.t.size(), 2.1, 0.23, nullptr));  // within tolerance
  }
  GIVEN("a single bump of 1 % in an otherwise exact decay") {
    Trace b = tr;
    b.V[100] *= 1.01;
    CHECK_FALSE(envelope_holds(b.t.data(), b.V.data(), b.t.size(), 2.0, 1e-3, &worst));
    CHECK(worst == Approx(1.01).epsilon(1e-9));
    CHECK(envelope_holds(b.t.data(), b.V.data(), b.t.size(), 2.0, 0.02));
  }
  GIVEN("degenerate inputs") {
    CHECK(envelope_holds(tr.t.data(), tr.V.data(), 0, 1.0, 0.0, &worst));
    const std::vector<double> t{0, 1}, V{0.0, 1e-300};
    CHECK_FALSE(envelope_holds(t.data(), V.data(), 2, 0.0, 0.0, &worst));
    CHECK(std::isinf(worst));
  }
}
