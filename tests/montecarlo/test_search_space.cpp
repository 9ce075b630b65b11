// Tests for montecarlo/search_space.hpp: the unit box whose uniform push-forward is the study's
// distribution of initial conditions.
//
// The push-forward of uniform points of the box (drawn with an independent generator, std::mt19937_64,
// so nothing here shares the sampler's RunRng) is compared with sample_initial_condition's draws by a
// two-sample Kolmogorov–Smirnov test at α = 0.001 on each marginal that matters: the tilt angle and the
// heading, the rotation angle, the ball radii and direction components, the position axes. A
// deliberately wrong map (radius R·u instead of R·u^(1/3)) must fail the same test (negative control),
// so a KS routine that cannot fail would be caught.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "quadsim/montecarlo/batch.hpp"  // default_study_sampler
#include "quadsim/montecarlo/sampler.hpp"
#include "quadsim/montecarlo/search_space.hpp"

using namespace quadsim::montecarlo;
using quadsim::math::body_z;
using quadsim::math::kPi;
using quadsim::math::rotation_angle;
using quadsim::math::tilt_angle;

namespace {

constexpr std::size_t kN = 20000;
constexpr std::uint64_t kSeed = 20251216;

// Two-sample KS statistic D = sup_x |F_a(x) − F_b(x)| (exact: evaluated at every jump of either ECDF).
double ks2(std::vector<double> a, std::vector<double> b) {
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  std::size_t i = 0, j = 0;
  double d = 0.0;
  while (i < a.size() && j < b.size()) {
    const double x = std::min(a[i], b[j]);
    while (i < a.size() && a[i] <= x) ++i;
    while (j < b.size() && b[j] <= x) ++j;
    d = std::max(d, std::abs(double(i) / a.size() - double(j) / b.size()));
  }
  return d;
}

// Asymptotic two-sample critical value at α = 0.001: c(α)·√((n + m)/(n m)), c = √(ln(2/α)/2) = 1.9495.
double ks2_critical(std::size_t n, std::size_t m) {
  return std::sqrt(std::log(2.0 / 0.001) / 2.0) * std::sqrt(double(n + m) / (double(n) * double(m)));
}

SamplerParams busy() {
  SamplerParams p;
  p.position_min = Vector3d(-2.0, -1.0, 0.5);
  p.position_max = Vector3d(2.0, 1.0, 3.0);
  p.velocity_radius = 2.5;
  p.body_rate_radius = 4.0;
  return p;
}

std::vector<InitialCondition> pushed(const SearchSpace& s, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> u(s.dim());
  std::vector<InitialCondition> out;
  for (std::size_t i = 0; i < n; ++i) {
    for (double& x : u) x = u01(gen);
    out.push_back(s.at(u.data()));
  }
  return out;
}

std::vector<InitialCondition> sampled(const SamplerParams& p, std::size_t n) {
  std::vector<InitialCondition> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(sample_initial_condition(p, kSeed, i));
  return out;
}

std::vector<double> column(const std::vector<InitialCondition>& v, const std::function<double(const InitialCondition&)>& f) {
  std::vector<double> c;
  c.reserve(v.size());
  for (const auto& x : v) c.push_back(f(x));
  return c;
}

double heading_of(const InitialCondition& c) { return quadsim::math::heading(c.attitude_WB); }
double tilt_of(const InitialCondition& c) { return tilt_angle(c.attitude_WB); }

}  // namespace

SCENARIO("The KS two-sample routine measures distance between samples", "[montecarlo][search_space][ks]") {
  THEN("identical samples are at distance 0, disjoint ones at distance 1") {
    std::vector<double> a{1, 2, 3}, b{1, 2, 3}, c{4, 5, 6};
    CHECK(ks2(a, b) == 0.0);
    CHECK(ks2(a, c) == 1.0);
  }
  THEN("a shift by a tenth of U[0,1) gives D = 0.1 (up to the grid)") {
    std::vector<double> a, b;
    for (int i = 0; i < 1000; ++i) {
      a.push_back(i / 1000.0);
      b.push_back(i / 1000.0 + 0.1);
    }
    CHECK(ks2(a, b) == Approx(0.1).margin(0.0011));
  }
}

SCENARIO("SearchSpace counts one coordinate per random quantity", "[montecarlo][search_space]") {
  GIVEN("the default study") {
    const SearchSpace s(default_study_sampler());
    THEN("3 attitude + 3 position + 3 velocity + 3 body-rate coordinates, named in that order") {
      REQUIRE(s.dim() == 12);
      const auto n = s.coordinate_names();
      REQUIRE(n.size() == 12);
      CHECK(n[0] == "attitude_u1");
      CHECK(n[3] == "position_x_u");
      CHECK(n[6] == "velocity_radius_u");
      CHECK(n[9] == "body_rate_radius_u");
      CHECK(n[11] == "body_rate_azimuth_u");
    }
  }
  GIVEN("a fixed attitude, one fixed position axis and no body rate") {
    SamplerParams p = busy();
    p.attitude = AttitudeDistribution::Fixed;
    p.fixed_attitude = quadsim::math::quat(0.6, 0.8, 0.0, 0.0);
    p.position_max[1] = p.position_min[1];
    p.body_rate_radius = 0.0;
    const SearchSpace s(p);
    THEN("2 position + 3 velocity coordinates; the fixed quantities are as given") {
      REQUIRE(s.dim() == 5);
      CHECK(s.coordinate_names()[1] == "position_z_u");
      const double u[5] = {0.25, 1.0, 1.0, 0.5, 0.0};
      const InitialCondition ic = s.at(u);
      CHECK(ic.attitude_WB.w() == 0.6);
      CHECK(ic.attitude_WB.x() == 0.8);
      CHECK(ic.position_W.x() == -1.0);  // −2 + 4·0.25
      CHECK(ic.position_W.y() == -1.0);  // fixed axis
      CHECK(ic.position_W.z() == 3.0);
      // radius R·1, polar z = 1 − 2·0.5 = 0, azimuth 0: the velocity is R e_x
      CHECK(ic.velocity_W.x() == Approx(2.5));
      CHECK(ic.velocity_W.y() == Approx(0.0).margin(1e-15));
      CHECK(ic.velocity_W.z() == Approx(0.0).margin(1e-15));
      CHECK(ic.body_rate_B.norm() == 0.0);
    }
  }
  GIVEN("nothing random") {
    SamplerParams p;
    p.attitude = AttitudeDistribution::Fixed;
    const SearchSpace s(p);
    THEN("dim 0, and at(nullptr) is the fixed state") {
      CHECK(s.dim() == 0);
      CHECK(s.at(nullptr).position_W.norm() == 0.0);
    }
  }
  GIVEN("invalid parameters or a NaN coordinate") {
    SamplerParams p = busy();
    p.velocity_radius = -1;
    CHECK_THROWS_WITH(SearchSpace(p), Catch::Contains("velocity_radius"));
    const SearchSpace s(busy());
    std::vector<double> u(s.dim(), 0.5);
    u[4] = std::nan("");
    CHECK_THROWS_WITH(s.at(u.data()), Catch::Contains("coordinate 4"));
  }
}

SCENARIO("SearchSpace reproduces the sampler's formulas on the attitude and the position", "[montecarlo][search_space]") {
  const SearchSpace s(busy());
  THEN("Shoemake at u1 = 0 is an inverted attitude (tilt 180°), at u1 = 1 upright up to heading") {
    std::vector<double> u(s.dim(), 0.3);
    u[0] = 0.0;
    CHECK(tilt_angle(s.at(u.data()).attitude_WB) == Approx(kPi));
    u[0] = 1.0;
    CHECK(tilt_angle(s.at(u.data()).attitude_WB) == Approx(0.0).margin(1e-7));
  }
  THEN("cos(tilt) = 2 u1 − 1 (Shoemake: body z_z = 1 − 2(x² + y²) = 1 − 2(1 − u1))") {
    std::vector<double> u(s.dim(), 0.7);
    for (double u1 : {0.1, 0.37, 0.5, 0.9}) {
      u[0] = u1;
      CHECK(body_z(s.at(u.data()).attitude_WB).z() == Approx(2 * u1 - 1).margin(1e-14));
    }
  }
  THEN("out-of-box coordinates are clamped onto the box") {
    std::vector<double> lo(s.dim(), -3.0), zero(s.dim(), 0.0);
    const InitialCondition a = s.at(lo.data()), b = s.at(zero.data());
    CHECK(a.position_W == b.position_W);
    CHECK(a.attitude_WB.coeffs() == b.attitude_WB.coeffs());
  }
  THEN("TiltLimited with a 180° cap stays defined at u1 = 1 (just short of n = −e_z)") {
    SamplerParams p = busy();
    p.attitude = AttitudeDistribution::TiltLimited;
    const SearchSpace t(p);
    std::vector<double> u(t.dim(), 1.0);
    const auto q = t.at(u.data()).attitude_WB;
    CHECK(std::isfinite(q.w()));
    CHECK(std::abs(q.norm() - 1.0) < 1e-12);
  }
}

SCENARIO("The push-forward of uniform points is the study's distribution (two-sample KS)", "[montecarlo][search_space][ks]") {
  const double crit = ks2_critical(kN, kN);
  for (const AttitudeDistribution att : {AttitudeDistribution::UniformSO3, AttitudeDistribution::TiltLimited}) {
    GIVEN(std::string(att == AttitudeDistribution::UniformSO3 ? "uniform SO(3)" : "tilt-limited (60°)") +
          " attitude, box position, velocity and body-rate balls") {
      SamplerParams p = busy();
      p.attitude = att;
      p.max_tilt_deg = 60.0;
      const SearchSpace s(p);
      const auto a = pushed(s, kN, 7), b = sampled(p, kN);
      const auto check = [&](const char* what, const std::function<double(const InitialCondition&)>& f) {
        const double d = ks2(column(a, f), column(b, f));
        INFO(what << ": D = " << d << ", critical " << crit);
        CHECK(d < crit);
      };
      THEN("the tilt, heading and rotation angle agree") {
        check("tilt", tilt_of);
        check("heading", heading_of);
        check("rotation angle", [](const InitialCondition& c) { return rotation_angle(c.attitude_WB); });
        check("body z azimuth", [](const InitialCondition& c) {
          const Vector3d z = body_z(c.attitude_WB);
          return std::atan2(z.y(), z.x());
        });
      }
      THEN("each position axis agrees") {
        for (int i = 0; i < 3; ++i) check("position", [i](const InitialCondition& c) { return c.position_W[i]; });
      }
      THEN("the ball radii and direction components agree") {
        check("speed", [](const InitialCondition& c) { return c.velocity_W.norm(); });
        check("body rate norm", [](const InitialCondition& c) { return c.body_rate_B.norm(); });
        for (int i = 0; i < 3; ++i) {
          check("velocity direction", [i](const InitialCondition& c) { return c.velocity_W[i] / c.velocity_W.norm(); });
          check("velocity component", [i](const InitialCondition& c) { return c.velocity_W[i]; });
          check("body rate component", [i](const InitialCondition& c) { return c.body_rate_B[i]; });
        }
      }
    }
  }
  GIVEN("a tilt band [30°, 100°] and body-rate and velocity shells") {
    SamplerParams p = busy();
    p.attitude = AttitudeDistribution::TiltLimited;
    p.min_tilt_deg = 30.0;
    p.max_tilt_deg = 100.0;
    p.body_rate_min_radius = 0.5 * p.body_rate_radius;
    p.velocity_min_radius = 0.25 * p.velocity_radius;
    const SearchSpace s(p);
    const auto a = pushed(s, kN, 9), b = sampled(p, kN);
    for (const auto& [what, f] : std::vector<std::pair<const char*, std::function<double(const InitialCondition&)>>>{
             {"tilt", tilt_of},
             {"speed", [](const InitialCondition& c) { return c.velocity_W.norm(); }},
             {"body rate norm", [](const InitialCondition& c) { return c.body_rate_B.norm(); }}}) {
      const double d = ks2(column(a, f), column(b, f));
      INFO(what << ": D = " << d << ", critical " << crit);
      CHECK(d < crit);
    }
  }
  GIVEN("a deliberately wrong map: ball radius R·u instead of R·u^(1/3) (negative control)") {
    const SamplerParams p = busy();
    const SearchSpace s(p);
    std::mt19937_64 gen(11);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::vector<double> u(s.dim());
    std::vector<double> wrong, right;
    for (std::size_t i = 0; i < kN; ++i) {
      for (double& x : u) x = u01(gen);
      const double r_correct = s.at(u.data()).velocity_W.norm();  // R u^(1/3)
      right.push_back(r_correct);
      wrong.push_back(p.velocity_radius * u[6]);  // R u, with the same radius coordinate
    }
    const auto b = column(sampled(p, kN), [](const InitialCondition& c) { return c.velocity_W.norm(); });
    const double d_wrong = ks2(wrong, b), d_right = ks2(right, b);
    INFO("D_wrong = " << d_wrong << ", D_right = " << d_right << ", critical " << crit);
    THEN("the same KS test rejects it, and accepts the right map on the same points") {
      CHECK(d_wrong > crit);
      CHECK(d_right < crit);
    }
  }
}
