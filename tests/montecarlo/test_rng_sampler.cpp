// Tests for montecarlo/rng.hpp and montecarlo/sampler.hpp.
//
// Pinned constants come from an independent Python transcription of the documented algorithms
// (SplitMix64/xoshiro256** reference C code, the RunRng key derivation and the sampler formulas);
// the SplitMix64 values are also the published test vector. Statistical checks use a fixed seed and
// a one-sample Kolmogorov–Smirnov test at α = 0.001, each paired with a deliberately wrong sampler
// that the same routine must reject, so a KS routine that cannot fail would be caught.
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

#include "quadsim/montecarlo/rng.hpp"
#include "quadsim/montecarlo/sampler.hpp"

using namespace quadsim::montecarlo;
using quadsim::math::body_z;
using quadsim::math::kPi;
using quadsim::math::quat;
using quadsim::math::rotation;
using quadsim::math::rotation_angle;
using quadsim::math::tilt_angle;

namespace {

constexpr std::size_t kN = 20000;
constexpr std::uint64_t kSeed = 20240611;

// D_n = sup_x |F_n(x) − F(x)|, exact for continuous F (checked at both sides of every jump).
double ks_statistic(std::vector<double> x, const std::function<double(double)>& cdf) {
  std::sort(x.begin(), x.end());
  const double n = static_cast<double>(x.size());
  double d = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double f = cdf(x[i]);
    d = std::max({d, f - static_cast<double>(i) / n, static_cast<double>(i + 1) / n - f});
  }
  return d;
}

// Asymptotic Kolmogorov tail P(√n·D > c) ≈ 2·exp(−2c²) = α ⇒ c = √(ln(2/α)/2) = 1.9495 for
// α = 0.001; accurate to well under 1 % at n = 20000. With a fixed seed the test is deterministic;
// the α only says how unlucky a correct sampler would have to be to fail it.
double ks_critical(std::size_t n) {
  return std::sqrt(std::log(2.0 / 0.001) / 2.0) / std::sqrt(static_cast<double>(n));
}

std::function<double(double)> uniform_cdf(double lo, double hi) {
  return [lo, hi](double x) { return std::clamp((x - lo) / (hi - lo), 0.0, 1.0); };
}

double mean(const std::vector<double>& x) {
  double s = 0.0;
  for (const double v : x) s += v;
  return s / static_cast<double>(x.size());
}

std::array<double, 13> flat(const InitialCondition& ic) {
  const Quat& q = ic.attitude_WB;
  return {ic.position_W.x(), ic.position_W.y(), ic.position_W.z(), ic.velocity_W.x(),
          ic.velocity_W.y(), ic.velocity_W.z(), ic.body_rate_B.x(), ic.body_rate_B.y(),
          ic.body_rate_B.z(), q.w(), q.x(), q.y(), q.z()};
}

bool bit_equal(const InitialCondition& a, const InitialCondition& b) {
  const auto fa = flat(a), fb = flat(b);
  return std::memcmp(fa.data(), fb.data(), sizeof(fa)) == 0;
}

SamplerParams busy_params() {
  SamplerParams p;
  p.position_min = Vector3d(-2.0, -1.0, 0.5);
  p.position_max = Vector3d(2.0, 1.0, 3.0);
  p.velocity_radius = 2.5;
  p.body_rate_radius = 4.0;
  return p;
}

std::vector<Quat> sample_attitudes(const SamplerParams& p, std::size_t n) {
  std::vector<Quat> q;
  q.reserve(n);
  for (std::size_t i = 0; i < n; ++i) q.push_back(sample_initial_condition(p, kSeed, i).attitude_WB);
  return q;
}

std::vector<double> angles(const std::vector<Quat>& q) {
  std::vector<double> a;
  for (const Quat& x : q) a.push_back(rotation_angle(x));
  return a;
}

std::vector<double> cos_tilts(const std::vector<Quat>& q) {
  std::vector<double> c;
  for (const Quat& x : q) c.push_back(body_z(x).z());
  return c;
}

// Haar measure: rotation angle θ has density (1 − cos θ)/π on [0, π].
double so3_angle_cdf(double t) { return (t - std::sin(t)) / kPi; }

}  // namespace

SCENARIO("The KS routine measures distance between distributions", "[montecarlo][ks]") {
  GIVEN("the exact mid-quantiles of U[0,1)") {
    std::vector<double> x;
    for (std::size_t i = 0; i < 1000; ++i) x.push_back((static_cast<double>(i) + 0.5) / 1000.0);
    THEN("D is half a step") { CHECK(ks_statistic(x, uniform_cdf(0, 1)) == Approx(0.0005)); }
    WHEN("they are shifted by 0.05") {
      for (double& v : x) v += 0.05;
      THEN("D is the shift plus half a step") {
        CHECK(ks_statistic(x, uniform_cdf(0, 1)) == Approx(0.0505));
      }
    }
  }
  THEN("the α = 0.001 critical value is 1.9495/√n") {
    CHECK(ks_critical(kN) * std::sqrt(double(kN)) == Approx(1.9495).epsilon(1e-4));
  }
}

SCENARIO("The raw generators match their reference outputs", "[montecarlo][rng]") {
  GIVEN("SplitMix64 seeded with 1234567 (published test vector)") {
    SplitMix64 sm(1234567);
    THEN("its first outputs are the published ones") {
      CHECK(sm.next() == 6457827717110365317ULL);
      CHECK(sm.next() == 3203168211198807973ULL);
      CHECK(sm.next() == 9817491932198370423ULL);
    }
  }
  GIVEN("xoshiro256** with state {1, 2, 3, 4}") {
    Xoshiro256ss x(1, 2, 3, 4);
    THEN("it matches the reference algorithm") {
      CHECK(x.next() == 11520ULL);  // rotl(2·5, 7)·9, by hand
      CHECK(x.next() == 0ULL);
      CHECK(x.next() == 1509978240ULL);
      CHECK(x.next() == 1215971899390074240ULL);
    }
  }
}

SCENARIO("RunRng derives its stream from seed and run index and stream as documented",
         "[montecarlo][rng]") {
  GIVEN("known (seed, run_index, stream) triples") {
    THEN("the raw outputs equal the reference derivation") {
      RunRng a(2024, 0);
      CHECK(a.next_u64() == 15640112984008255269ULL);
      CHECK(a.next_u64() == 9745815406252483246ULL);
      CHECK(a.next_u64() == 17722150081298076820ULL);
      RunRng b(2024, 1);
      CHECK(b.next_u64() == 8638291970240299475ULL);
      CHECK(b.next_u64() == 4476266711379619784ULL);
      RunRng c(2024, 0, 1);
      CHECK(c.next_u64() == 17520953831906338401ULL);
      RunRng z(0, 0);
      CHECK(z.next_u64() == 11091344671253066420ULL);
    }
    THEN("uniform() is the top 53 bits times 2^-53") {
      CHECK(RunRng(2024, 0).uniform() == 0.8478522237590247);
      CHECK(RunRng(2024, 1).uniform() == 0.46828274603493103);
      RunRng raw(7, 7), u(7, 7);
      for (int i = 0; i < 1000; ++i) {
        REQUIRE(u.uniform() == static_cast<double>(raw.next_u64() >> 11) / 9007199254740992.0);
      }
    }
  }
  GIVEN("many draws from one stream") {
    RunRng rng(kSeed, 3);
    std::vector<double> u(100000);
    for (double& v : u) v = rng.uniform();
    THEN("they lie in [0, 1) and pass KS against U[0,1)") {
      CHECK(*std::min_element(u.begin(), u.end()) >= 0.0);
      CHECK(*std::max_element(u.begin(), u.end()) < 1.0);
      CHECK(ks_statistic(u, uniform_cdf(0, 1)) < ks_critical(u.size()));
    }
    THEN("uniform(lo, hi) stays in [lo, hi]") {
      RunRng r2(kSeed, 4);
      for (int i = 0; i < 10000; ++i) {
        const double x = r2.uniform(-3.0, 5.0);
        REQUIRE(x >= -3.0);
        REQUIRE(x <= 5.0);
      }
    }
  }
  GIVEN("the first draw of consecutive run indices") {
    // A weak derivation (e.g. seeding xoshiro with seed + index) correlates neighbouring runs.
    std::vector<double> first(kN + 1);
    for (std::size_t i = 0; i <= kN; ++i) first[i] = RunRng(kSeed, i).uniform();
    THEN("neighbours are uncorrelated (|r| < 4/√n) and the draws are uniform") {
      double sxy = 0, sxx = 0;
      for (std::size_t i = 0; i < kN; ++i) {
        sxy += (first[i] - 0.5) * (first[i + 1] - 0.5);
        sxx += (first[i] - 0.5) * (first[i] - 0.5);
      }
      CHECK(std::abs(sxy / sxx) < 4.0 / std::sqrt(double(kN)));
      CHECK(ks_statistic(first, uniform_cdf(0, 1)) < ks_critical(first.size()));
    }
    THEN("different seeds, indices and streams give different streams") {
      CHECK(RunRng(1, 0).next_u64() != RunRng(2, 0).next_u64());
      CHECK(RunRng(1, 0).next_u64() != RunRng(1, 1).next_u64());
      CHECK(RunRng(1, 0, 0).next_u64() != RunRng(1, 0, 1).next_u64());
      CHECK(RunRng(0, 1).next_u64() != RunRng(1, 0).next_u64());  // not symmetric in its arguments
    }
  }
}

SCENARIO("normal() draws from N(0, 1)", "[montecarlo][rng]") {
  GIVEN("20000 draws") {
    RunRng rng(kSeed, 11);
    std::vector<double> x(kN);
    for (double& v : x) v = rng.normal();
    THEN("mean, variance and the KS test agree with N(0, 1)") {
      const double m = mean(x);
      double var = 0;
      for (const double v : x) var += (v - m) * (v - m);
      var /= double(kN - 1);
      CHECK(std::abs(m) < 4.0 / std::sqrt(double(kN)));
      CHECK(std::abs(var - 1.0) < 4.0 * std::sqrt(2.0 / double(kN)));
      const auto phi = [](double t) { return 0.5 * std::erfc(-t / std::sqrt(2.0)); };
      CHECK(ks_statistic(x, phi) < ks_critical(kN));
      AND_THEN("uniform draws are rejected by the same test (negative control)") {
        RunRng bad(kSeed, 12);
        std::vector<double> y(kN);
        for (double& v : y) v = bad.uniform(-std::sqrt(3.0), std::sqrt(3.0));  // mean 0, var 1
        CHECK(ks_statistic(y, phi) > ks_critical(kN));
      }
    }
    THEN("the same stream repeats bit-identically") {
      RunRng again(kSeed, 11);
      for (const double v : x) REQUIRE(again.normal() == v);
    }
  }
}

SCENARIO("Initial conditions are a pure function of params and seed and index", "[montecarlo][sampler]") {
  const SamplerParams p = busy_params();
  GIVEN("the same (seed, index) twice") {
    THEN("the samples are bit-identical") {
      for (std::uint64_t i = 0; i < 100; ++i) {
        REQUIRE(bit_equal(sample_initial_condition(p, kSeed, i), sample_initial_condition(p, kSeed, i)));
      }
    }
  }
  GIVEN("different indices or seeds") {
    THEN("every component differs") {
      const auto a = flat(sample_initial_condition(p, kSeed, 0));
      const auto b = flat(sample_initial_condition(p, kSeed, 1));
      const auto c = flat(sample_initial_condition(p, kSeed + 1, 0));
      for (std::size_t k = 0; k < a.size(); ++k) {
        CHECK(a[k] != b[k]);
        CHECK(a[k] != c[k]);
      }
    }
  }
  GIVEN("indices sampled forwards, backwards and interleaved") {
    constexpr std::size_t n = 200;
    std::vector<InitialCondition> fwd(n), bwd(n), mixed(n);
    for (std::size_t i = 0; i < n; ++i) fwd[i] = sample_initial_condition(p, kSeed, i);
    for (std::size_t i = n; i-- > 0;) bwd[i] = sample_initial_condition(p, kSeed, i);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = (k * 37) % n;  // 37 coprime with 200: a permutation
      mixed[i] = sample_initial_condition(p, kSeed, i);
    }
    THEN("each index gets the same sample regardless of order") {
      for (std::size_t i = 0; i < n; ++i) {
        REQUIRE(bit_equal(fwd[i], bwd[i]));
        REQUIRE(bit_equal(fwd[i], mixed[i]));
      }
    }
  }
  GIVEN("params that differ only in velocity_radius") {
    SamplerParams q = p;
    q.velocity_radius = 0.7;
    THEN("attitude, position and body rate are unchanged (independent sub-streams)") {
      for (std::uint64_t i = 0; i < 50; ++i) {
        const auto a = sample_initial_condition(p, kSeed, i), b = sample_initial_condition(q, kSeed, i);
        REQUIRE(flat(a)[9] == flat(b)[9]);
        REQUIRE(a.attitude_WB.vec() == b.attitude_WB.vec());
        REQUIRE(a.position_W == b.position_W);
        REQUIRE(a.body_rate_B == b.body_rate_B);
        REQUIRE((a.velocity_W / p.velocity_radius - b.velocity_W / q.velocity_radius).norm() < 1e-15);
      }
    }
  }
  GIVEN("seed 2024, index 0") {
    const InitialCondition ic = sample_initial_condition(p, 2024, 0);
    THEN("attitude and velocity match the reference transcription of the documented algorithm") {
      const Quat& q = ic.attitude_WB;  // Shoemake via libm sin/cos: equal to rounding
      CHECK(q.w() == Approx(0.433841927707177).margin(1e-15));
      CHECK(q.x() == Approx(-0.22365327217330364).margin(1e-15));
      CHECK(q.y() == Approx(-0.012899744866486821).margin(1e-15));
      CHECK(q.z() == Approx(0.8726935270711446).margin(1e-15));
      // Ball rejection is plain IEEE arithmetic: bit-exact on every platform.
      CHECK(ic.velocity_W.x() == 1.5939891608725998);
      CHECK(ic.velocity_W.y() == 1.659131652812359);
      CHECK(ic.velocity_W.z() == 0.744890376600984);
    }
  }
}

SCENARIO("UniformSO3 samples the Haar measure", "[montecarlo][sampler][so3]") {
  SamplerParams p;
  p.attitude = AttitudeDistribution::UniformSO3;
  const std::vector<Quat> q = sample_attitudes(p, kN);
  const double crit = ks_critical(kN);

  THEN("quaternions are unit and canonical (w >= 0)") {
    for (const Quat& x : q) {
      REQUIRE(std::abs(x.norm() - 1.0) < 1e-14);
      REQUIRE(x.w() >= 0.0);
    }
  }
  THEN("the rotation angle has CDF (θ − sin θ)/π") {
    CHECK(ks_statistic(angles(q), so3_angle_cdf) < crit);
  }
  THEN("the body z and body x axes are uniform on the sphere (z-components uniform in [-1, 1])") {
    CHECK(ks_statistic(cos_tilts(q), uniform_cdf(-1, 1)) < crit);
    std::vector<double> xz, az;
    for (const Quat& x : q) {
      xz.push_back(rotation(x)(2, 0));
      az.push_back(std::atan2(body_z(x).y(), body_z(x).x()));
    }
    CHECK(ks_statistic(xz, uniform_cdf(-1, 1)) < crit);
    CHECK(ks_statistic(az, uniform_cdf(-kPi, kPi)) < crit);
  }
  THEN("the mean of x, y, z is 0 within 4σ (σ = ½/√n since E[x²] = ¼)") {
    std::vector<double> xs, ys, zs;
    for (const Quat& x : q) {
      xs.push_back(x.x());
      ys.push_back(x.y());
      zs.push_back(x.z());
    }
    const double bound = 4.0 * 0.5 / std::sqrt(double(kN));
    CHECK(std::abs(mean(xs)) < bound);
    CHECK(std::abs(mean(ys)) < bound);
    CHECK(std::abs(mean(zs)) < bound);
  }
  THEN("deliberately wrong samplers fail the same KS tests (negative controls)") {
    RunRng rng(kSeed, 0);
    std::vector<Quat> cube, uniform_angle;
    for (std::size_t i = 0; i < kN; ++i) {
      // (a) normalised uniform-cube 4-vector: piles mass towards the cube's corners.
      const double w = rng.uniform(-1, 1), x = rng.uniform(-1, 1), y = rng.uniform(-1, 1),
                   z = rng.uniform(-1, 1);
      cube.push_back(quat(w, x, y, z).normalized());
      // (b) uniform axis on the sphere, rotation angle uniform in [0, π).
      const double c = rng.uniform(-1, 1), phi = rng.uniform(0, 2 * kPi), t = rng.uniform(0, kPi);
      const double s = std::sqrt(1 - c * c);
      uniform_angle.push_back(quadsim::math::q_axis(Vector3d(s * std::cos(phi), s * std::sin(phi), c), t));
    }
    const double d_cube = ks_statistic(angles(cube), so3_angle_cdf);
    const double d_angle = ks_statistic(angles(uniform_angle), so3_angle_cdf);
    INFO("D_cube = " << d_cube << ", D_uniform_angle = " << d_angle << ", critical = " << crit);
    CHECK(d_cube > crit);
    CHECK(d_angle > crit);
  }
}

SCENARIO("TiltLimited samples a uniform cap with uniform heading", "[montecarlo][sampler][tilt]") {
  for (const double max_deg : {30.0, 90.0}) {
    GIVEN("max_tilt_deg = " << max_deg) {
      SamplerParams p;
      p.attitude = AttitudeDistribution::TiltLimited;
      p.max_tilt_deg = max_deg;
      const std::vector<Quat> q = sample_attitudes(p, kN);
      const double t_max = max_deg * kPi / 180.0, c_min = std::cos(t_max);
      THEN("tilt never exceeds the limit and quaternions are canonical") {
        for (const Quat& x : q) {
          REQUIRE(tilt_angle(x) <= t_max + 1e-12);
          REQUIRE(x.w() >= 0.0);
          REQUIRE(std::abs(x.norm() - 1.0) < 1e-14);
        }
      }
      THEN("cos(tilt), the tilt azimuth and the heading are uniform") {
        CHECK(ks_statistic(cos_tilts(q), uniform_cdf(c_min, 1)) < ks_critical(kN));
        std::vector<double> az, psi;
        for (const Quat& x : q) {
          az.push_back(std::atan2(body_z(x).y(), body_z(x).x()));
          psi.push_back(quadsim::math::wrap(quadsim::math::heading(x)));
        }
        CHECK(ks_statistic(az, uniform_cdf(-kPi, kPi)) < ks_critical(kN));
        CHECK(ks_statistic(psi, uniform_cdf(-kPi, kPi)) < ks_critical(kN));
      }
      THEN("a tilt uniform in angle rather than area fails the same test (negative control)") {
        RunRng rng(kSeed, 1);
        std::vector<double> c(kN);
        for (double& v : c) v = std::cos(rng.uniform(0, t_max));
        CHECK(ks_statistic(c, uniform_cdf(c_min, 1)) > ks_critical(kN));
      }
    }
  }
  GIVEN("max_tilt_deg = 180") {
    SamplerParams p;
    p.attitude = AttitudeDistribution::TiltLimited;
    p.max_tilt_deg = 180.0;
    THEN("the swing-twist construction reproduces the Haar rotation-angle law") {
      CHECK(ks_statistic(angles(sample_attitudes(p, kN)), so3_angle_cdf) < ks_critical(kN));
    }
  }
}

SCENARIO("Velocity and body rate are uniform in solid balls", "[montecarlo][sampler][ball]") {
  SamplerParams p = busy_params();
  p.velocity_radius = 3.0;
  p.body_rate_radius = 5.0;
  std::vector<Vector3d> v, w;
  for (std::size_t i = 0; i < kN; ++i) {
    const InitialCondition ic = sample_initial_condition(p, kSeed, i);
    v.push_back(ic.velocity_W);
    w.push_back(ic.body_rate_B);
  }
  for (const auto& [name, pts, radius] :
       {std::make_tuple("velocity", &v, 3.0), std::make_tuple("body rate", &w, 5.0)}) {
    GIVEN("the sampled " << name) {
      THEN("|x| <= R, radius CDF (r/R)^3, direction uniform") {
        std::vector<double> r, cz, az;
        for (const Vector3d& x : *pts) {
          REQUIRE(x.norm() <= radius * (1 + 1e-15));
          r.push_back(x.norm());
          cz.push_back(x.z() / x.norm());
          az.push_back(std::atan2(x.y(), x.x()));
        }
        const double R = radius;
        const auto radius_cdf = [R](double s) { return std::pow(std::clamp(s / R, 0.0, 1.0), 3); };
        CHECK(ks_statistic(r, radius_cdf) < ks_critical(kN));
        CHECK(ks_statistic(cz, uniform_cdf(-1, 1)) < ks_critical(kN));
        CHECK(ks_statistic(az, uniform_cdf(-kPi, kPi)) < ks_critical(kN));
        AND_THEN("a radius uniform in [0, R) fails the same test (negative control)") {
          RunRng rng(kSeed, 2);
          std::vector<double> bad(kN);
          for (double& s : bad) s = rng.uniform(0, R);
          CHECK(ks_statistic(bad, radius_cdf) > ks_critical(kN));
        }
      }
    }
  }
  GIVEN("zero radii") {
    SamplerParams z;
    THEN("velocity and body rate are exactly zero") {
      const InitialCondition ic = sample_initial_condition(z, kSeed, 5);
      CHECK(ic.velocity_W == Vector3d::Zero());
      CHECK(ic.body_rate_B == Vector3d::Zero());
    }
  }
}

SCENARIO("Positions are uniform in the box and a Fixed attitude is returned as given",
         "[montecarlo][sampler]") {
  SamplerParams p;
  p.position_min = Vector3d(-1.0, 2.0, 5.0);
  p.position_max = Vector3d(1.0, 2.0, 10.0);  // y fixed
  p.attitude = AttitudeDistribution::Fixed;
  p.fixed_attitude = quat(0.5, 0.5, -0.5, 0.5);
  std::vector<double> x, z;
  for (std::size_t i = 0; i < kN; ++i) {
    const InitialCondition ic = sample_initial_condition(p, kSeed, i);
    REQUIRE(ic.position_W.x() >= -1.0);
    REQUIRE(ic.position_W.x() <= 1.0);
    REQUIRE(ic.position_W.y() == 2.0);
    REQUIRE(ic.position_W.z() >= 5.0);
    REQUIRE(ic.position_W.z() <= 10.0);
    REQUIRE(ic.attitude_WB.w() == 0.5);
    REQUIRE(ic.attitude_WB.vec() == Vector3d(0.5, -0.5, 0.5));
    x.push_back(ic.position_W.x());
    z.push_back(ic.position_W.z());
  }
  CHECK(ks_statistic(x, uniform_cdf(-1, 1)) < ks_critical(kN));
  CHECK(ks_statistic(z, uniform_cdf(5, 10)) < ks_critical(kN));
}

SCENARIO("Invalid sampler parameters are rejected with a clear message", "[montecarlo][sampler]") {
  const auto error_of = [](const SamplerParams& p) { return validate(p).value_or(""); };
  GIVEN("default and typical parameters") {
    THEN("they are valid") {
      CHECK_FALSE(validate(SamplerParams{}));
      CHECK_FALSE(validate(busy_params()));
      SamplerParams t;
      t.attitude = AttitudeDistribution::TiltLimited;
      t.max_tilt_deg = 180.0;
      CHECK_FALSE(validate(t));
    }
  }
  GIVEN("each kind of bad parameter") {
    SamplerParams p = busy_params();
    WHEN("a radius is negative or NaN") {
      p.velocity_radius = -1.0;
      CHECK_THAT(error_of(p), Catch::Contains("velocity_radius"));
      p.velocity_radius = 1.0;
      p.body_rate_radius = std::nan("");
      CHECK_THAT(error_of(p), Catch::Contains("body_rate_radius"));
    }
    WHEN("position_min exceeds position_max on one axis") {
      p.position_min.y() = 1.5;
      CHECK_THAT(error_of(p), Catch::Contains("position_min[1]"));
    }
    WHEN("a box bound is not finite") {
      p.position_max.x() = std::numeric_limits<double>::infinity();
      CHECK_THAT(error_of(p), Catch::Contains("position_max[0]"));
    }
    WHEN("max_tilt_deg is outside (0, 180] for TiltLimited") {
      p.attitude = AttitudeDistribution::TiltLimited;
      for (const double bad : {0.0, -10.0, 180.5, std::nan("")}) {
        p.max_tilt_deg = bad;
        CHECK_THAT(error_of(p), Catch::Contains("max_tilt_deg"));
      }
    }
    WHEN("the fixed attitude is not a unit quaternion") {
      p.attitude = AttitudeDistribution::Fixed;
      p.fixed_attitude = quat(1.0, 1.0, 0.0, 0.0);
      CHECK_THAT(error_of(p), Catch::Contains("fixed_attitude"));
    }
    THEN("sampling with bad parameters throws std::invalid_argument") {
      p.velocity_radius = -1.0;
      CHECK_THROWS_AS(sample_initial_condition(p, kSeed, 0), std::invalid_argument);
    }
  }
}

SCENARIO("TiltLimited with min_tilt_deg samples a band uniformly by area, and a fixed tilt exactly", "[montecarlo][sampler][tilt]") {
  SamplerParams p;
  p.attitude = AttitudeDistribution::TiltLimited;
  p.min_tilt_deg = 40.0;
  p.max_tilt_deg = 110.0;
  const std::vector<Quat> q = sample_attitudes(p, kN);
  const double c_lo = std::cos(110.0 * kPi / 180.0), c_hi = std::cos(40.0 * kPi / 180.0);
  THEN("cos(tilt) is uniform on [cos 110°, cos 40°] (KS, alpha = 0.001)") {
    CHECK(ks_statistic(cos_tilts(q), uniform_cdf(c_lo, c_hi)) < ks_critical(kN));
    AND_THEN("the cap's law [cos 110°, 1] fails the same test (negative control)") {
      CHECK(ks_statistic(cos_tilts(q), uniform_cdf(c_lo, 1.0)) > ks_critical(kN));
    }
  }
  GIVEN("min_tilt_deg = max_tilt_deg = 75") {
    p.min_tilt_deg = p.max_tilt_deg = 75.0;
    for (const Quat& x : sample_attitudes(p, 200)) REQUIRE(tilt_angle(x) == Approx(75.0 * kPi / 180.0).epsilon(1e-12));
  }
  GIVEN("a band above max_tilt_deg") {
    p.min_tilt_deg = 120.0;
    CHECK(validate(p).value_or("").find("min_tilt_deg") != std::string::npos);
  }
}

SCENARIO("A min radius samples the shell uniformly by volume, and equal radii fix the norm", "[montecarlo][sampler][ball]") {
  SamplerParams p = busy_params();
  p.body_rate_min_radius = 2.0;
  p.body_rate_radius = 5.0;
  p.velocity_min_radius = p.velocity_radius = 0.7;
  std::vector<double> r3, cz, az;
  for (std::size_t i = 0; i < kN; ++i) {
    const InitialCondition ic = sample_initial_condition(p, kSeed, i);
    REQUIRE(ic.velocity_W.norm() == Approx(0.7).epsilon(1e-12));
    const double r = ic.body_rate_B.norm();
    REQUIRE(r >= 2.0 - 1e-12);
    REQUIRE(r <= 5.0 + 1e-12);
    r3.push_back(r * r * r);
    cz.push_back(ic.body_rate_B.z() / r);
    az.push_back(std::atan2(ic.body_rate_B.y(), ic.body_rate_B.x()));
  }
  THEN("r^3 is uniform on [8, 125], and the direction uniform (KS, alpha = 0.001 each)") {
    CHECK(ks_statistic(r3, uniform_cdf(8.0, 125.0)) < ks_critical(kN));
    CHECK(ks_statistic(cz, uniform_cdf(-1.0, 1.0)) < ks_critical(kN));
    CHECK(ks_statistic(az, uniform_cdf(-kPi, kPi)) < ks_critical(kN));
    AND_THEN("r uniform on [2, 5] (the wrong law) fails (negative control)") {
      std::vector<double> r(r3.size());
      for (std::size_t i = 0; i < r.size(); ++i) r[i] = std::cbrt(r3[i]);
      CHECK(ks_statistic(r, uniform_cdf(2.0, 5.0)) > ks_critical(kN));
    }
  }
  THEN("a min radius above the radius is refused naming it") {
    p.body_rate_min_radius = 6.0;
    CHECK(validate(p).value_or("").find("body_rate_min_radius") != std::string::npos);
  }
}
