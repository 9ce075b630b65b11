// Issue 7: the fixed-length N_Vector operations (sim/fixed_nvector.hpp) must compute exactly what
// nvector_serial computes — bit for bit, op by op and over whole CVODE flights.
#include <catch2/catch.hpp>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "quadsim/io/config.hpp"
#include "quadsim/sim/fixed_nvector.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;

namespace {

constexpr int N = sim::kFixedLength;

// Two identical sets of vectors: `ser` with nvector_serial's ops, `fix` with the fixed-length ops.
struct Twin {
  SUNContext ctx = nullptr;
  std::vector<N_Vector> ser, fix;
  explicit Twin(int count) {
    SUNContext_Create(nullptr, &ctx);
    N_Vector s0 = N_VNew_Serial(N, ctx), f0 = N_VNew_Serial(N, ctx);
    REQUIRE(sim::install_fixed_length_ops(f0));
    ser.push_back(s0);
    fix.push_back(f0);
    for (int i = 1; i < count; ++i) {
      ser.push_back(N_VClone(s0));
      fix.push_back(N_VClone(f0));  // clones inherit the replaced ops
    }
  }
  ~Twin() {
    for (auto v : ser) N_VDestroy(v);
    for (auto v : fix) N_VDestroy(v);
    SUNContext_Free(&ctx);
  }
  void fill(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (std::size_t k = 0; k < ser.size(); ++k)
      for (int i = 0; i < N; ++i) NV_Ith_S(ser[k], i) = NV_Ith_S(fix[k], i) = u(rng) * std::pow(10.0, u(rng));
  }
  bool same() const {
    for (std::size_t k = 0; k < ser.size(); ++k)
      if (std::memcmp(N_VGetArrayPointer(ser[k]), N_VGetArrayPointer(fix[k]), sizeof(double) * N) != 0) return false;
    return true;
  }
};

bool bits_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

SCENARIO("Fixed-length vector ops reproduce nvector_serial bit for bit", "[sim][fixed_nvector]") {
  GIVEN("random vectors spanning 12 decades and every coefficient case of N_VLinearSum") {
    std::mt19937_64 rng(7);
    Twin t(4);
    // 1, −1, equal, opposite, zero and generic coefficients reach every branch of N_VLinearSum_Serial.
    const std::vector<double> coef = {1.0, -1.0, 0.0, 0.37, -0.37, 2.5, -1e-3};
    // Argument patterns: distinct vectors and the exact aliasing CVODE uses (z == x, z == y).
    const std::vector<std::array<int, 3>> pattern = {{0, 1, 2}, {0, 1, 1}, {0, 1, 0}, {0, 0, 2}, {0, 0, 0}};
    WHEN("N_VLinearSum runs with every coefficient pair and aliasing pattern") {
      int cases = 0;
      for (double a : coef)
        for (double b : coef)
          for (const auto& p : pattern) {
            t.fill(rng);
            N_VLinearSum(a, t.ser[p[0]], b, t.ser[p[1]], t.ser[p[2]]);
            N_VLinearSum(a, t.fix[p[0]], b, t.fix[p[1]], t.fix[p[2]]);
            INFO("a = " << a << ", b = " << b << ", args " << p[0] << p[1] << p[2]);
            REQUIRE(t.same());
            ++cases;
          }
      THEN("all " << cases << " cases agree") { CHECK(cases == 245); }
    }
    WHEN("the element-wise ops run, in place and out of place") {
      for (double c : coef)
        for (int z : {1, 0}) {
          t.fill(rng);
          N_VScale(c, t.ser[0], t.ser[z]);
          N_VScale(c, t.fix[0], t.fix[z]);
          REQUIRE(t.same());
          N_VAddConst(t.ser[0], c, t.ser[z]);
          N_VAddConst(t.fix[0], c, t.fix[z]);
          REQUIRE(t.same());
          N_VConst(c, t.ser[z]);
          N_VConst(c, t.fix[z]);
          REQUIRE(t.same());
        }
      t.fill(rng);
      N_VAbs(t.ser[0], t.ser[1]); N_VAbs(t.fix[0], t.fix[1]);
      N_VInv(t.ser[2], t.ser[3]); N_VInv(t.fix[2], t.fix[3]);
      REQUIRE(t.same());
      N_VProd(t.ser[0], t.ser[1], t.ser[2]); N_VProd(t.fix[0], t.fix[1], t.fix[2]);
      N_VDiv(t.ser[3], t.ser[1], t.ser[0]); N_VDiv(t.fix[3], t.fix[1], t.fix[0]);
      THEN("the results are identical") { CHECK(t.same()); }
    }
    WHEN("the reductions run") {
      for (int rep = 0; rep < 20; ++rep) {
        t.fill(rng);
        REQUIRE(bits_equal(N_VWrmsNorm(t.ser[0], t.ser[1]), N_VWrmsNorm(t.fix[0], t.fix[1])));
        REQUIRE(bits_equal(N_VWSqrSumLocal(t.ser[0], t.ser[1]), N_VWSqrSumLocal(t.fix[0], t.fix[1])));
        REQUIRE(bits_equal(N_VDotProd(t.ser[0], t.ser[1]), N_VDotProd(t.fix[0], t.fix[1])));
        REQUIRE(bits_equal(N_VMaxNorm(t.ser[2]), N_VMaxNorm(t.fix[2])));
        REQUIRE(bits_equal(N_VMin(t.ser[3]), N_VMin(t.fix[3])));
      }
      N_VConst(0.0, t.ser[0]); N_VConst(0.0, t.fix[0]);
      THEN("they agree, including the zero norm") {
        CHECK(N_VWrmsNorm(t.fix[0], t.fix[1]) == 0.0);
        CHECK(bits_equal(N_VWrmsNorm(t.ser[0], t.ser[1]), N_VWrmsNorm(t.fix[0], t.fix[1])));
      }
    }
    WHEN("the fused operations run (against the generic fallback loops of sundials_nvector.c)") {
      double c[4] = {1.0, -0.5, -1.0, 3.0};
      for (int nvec = 1; nvec <= 3; ++nvec) {
        t.fill(rng);
        // Serial vectors have fused ops disabled, so the wrapper runs the fallback loop.
        N_VLinearCombination(nvec, c, t.ser.data(), t.ser[3]);
        N_VLinearCombination(nvec, c, t.fix.data(), t.fix[3]);
        REQUIRE(t.same());
        N_Vector Ys[2] = {t.ser[1], t.ser[2]}, Yf[2] = {t.fix[1], t.fix[2]};
        N_VScaleAddMulti(std::min(nvec, 2), c + 1, t.ser[0], Ys, Ys);
        N_VScaleAddMulti(std::min(nvec, 2), c + 1, t.fix[0], Yf, Yf);
        REQUIRE(t.same());
        N_VScaleVectorArray(nvec, c, t.ser.data(), t.ser.data());
        N_VScaleVectorArray(nvec, c, t.fix.data(), t.fix.data());
        REQUIRE(t.same());
      }
      THEN("the results are identical") { CHECK(t.same()); }
    }
    WHEN("the fused operations write over one of their inputs") {
      double c[3] = {0.7, -1.0, 1.0};
      for (int out : {0, 1}) {  // z == X[0] (read once, first) and z == X[1] (read after z is written)
        t.fill(rng);
        N_VLinearCombination(3, c, t.ser.data(), t.ser[out]);
        N_VLinearCombination(3, c, t.fix.data(), t.fix[out]);
        REQUIRE(t.same());
      }
      t.fill(rng);
      N_Vector Ys[2] = {t.ser[1], t.ser[2]}, Zs[2] = {t.ser[0], t.ser[3]};  // Z[0] == x
      N_Vector Yf[2] = {t.fix[1], t.fix[2]}, Zf[2] = {t.fix[0], t.fix[3]};
      N_VScaleAddMulti(2, c, t.ser[0], Ys, Zs);
      N_VScaleAddMulti(2, c, t.fix[0], Yf, Zf);
      THEN("they still agree with the fallback order") { CHECK(t.same()); }
    }
  }
  GIVEN("a serial vector of another length") {
    SUNContext ctx = nullptr;
    SUNContext_Create(nullptr, &ctx);
    N_Vector v = N_VNew_Serial(N - 1, ctx);
    auto* before = v->ops->nvlinearsum;
    THEN("the ops are refused and left untouched") {
      CHECK_FALSE(sim::install_fixed_length_ops(v));
      CHECK(v->ops->nvlinearsum == before);
    }
    N_VDestroy(v);
    SUNContext_Free(&ctx);
  }
}

SCENARIO("CVODE flights are bit-identical with the fixed-length and the serial vector", "[sim][fixed_nvector]") {
  for (const char* method : {"adams", "bdf"}) {
    GIVEN(std::string("a closed-loop 93 degree recovery on CVODE ") + method) {
      io::Config c = io::load_config(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
      c.simulation.duration = 2.0;
      c.simulation.integrator.cvode.method =
          std::string(method) == "adams" ? sim::CvodeSettings::Method::Adams : sim::CvodeSettings::Method::Bdf;
      c.initial_state.attitude_WB = math::Quat(Eigen::AngleAxisd(1.62, Eigen::Vector3d(1, 2, 0).normalized()));
      c.initial_state.body_rate_B = Eigen::Vector3d(0.4, -0.3, 0.2);
      auto fly = [&](bool fixed) {
        io::Config ci = c;
        ci.simulation.integrator.cvode.fixed_length_vector = fixed;
        sim::Simulator s(std::make_shared<const sim::FlightModel>(ci));
        sim::TrajectoryLog log;
        sim::FlightResult r = s.fly(ci.initial_state, &log);
        return std::make_pair(r, log);
      };
      const auto [rs, ls] = fly(false);
      const auto [rf, lf] = fly(true);
      THEN("state, work counters and every logged value agree exactly") {
        REQUIRE(rs.status == sim::FlightStatus::Ok);
        CHECK(std::memcmp(rs.final_state.data(), rf.final_state.data(), sizeof(double) * model::kStateSize) == 0);
        CHECK(rs.integrator.steps == rf.integrator.steps);
        CHECK(rs.integrator.rhs_evals == rf.integrator.rhs_evals);
        CHECK(rs.integrator.error_test_fails == rf.integrator.error_test_fails);
        REQUIRE(ls.rows().size() == lf.rows().size());
        CHECK(std::memcmp(ls.rows().data(), lf.rows().data(), ls.rows().size() * sizeof(ls.rows()[0])) == 0);
        // The flight really exercised CVODE: restarts at every sample, several steps each.
        CHECK(rs.integrator.steps > 3 * rs.integrator.periods);
      }
    }
  }
}
