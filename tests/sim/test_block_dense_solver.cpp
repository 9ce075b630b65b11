// The block dense solver of BDF with rotor lag (src/sim/block_dense_solver.hpp) against SUNDIALS'
// dense solver: the same factors and solutions to the bit on random matrices of the rotor-lag
// structure (with row pivoting), a correct solve (residual) whether or not the structure is there,
// and whole BDF flights with rotor lag identical with either solver.
#include <catch2/catch.hpp>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "../../src/sim/block_dense_solver.hpp"
#include "../support/checked_flight.hpp"
#include "../support/test_configs.hpp"
#include "quadsim/io/config.hpp"
#include "quadsim/model/state.hpp"
#include "quadsim/sim/simulation.hpp"

using namespace quadsim;
using nlohmann::json;

namespace {

constexpr long kN = model::kExtendedStateSize, kNb = model::kStateSize;

struct Sundials {
  SUNContext ctx = nullptr;
  Sundials() { SUNContext_Create(nullptr, &ctx); }
  ~Sundials() { SUNContext_Free(&ctx); }
};

// A Newton matrix like CVODE's, I − γJ, with J of the rotor-lag form: dense 13×17 top rows, the
// lower-left 4×13 block −γ·0 = −0 (as CVODE's SUNMatScaleAddI leaves it), a diagonal rotor block.
// `mess` puts a nonzero where the structure says zero.
void fill(SUNMatrix A, std::mt19937_64& rng, bool mess) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double gamma = 1e-3 * (1.0 + u(rng));
  for (long j = 0; j < kN; ++j)
    for (long i = 0; i < kN; ++i) {
      double J = 0.0;
      if (i < kNb) J = 1e3 * u(rng);                     // the rigid body's rows, large so rows swap
      else if (i == j) J = -1.0 / (0.02 + 0.01 * u(rng));  // −1/τ
      SM_ELEMENT_D(A, i, j) = (i == j ? 1.0 : 0.0) - gamma * J;
    }
  if (mess) SM_ELEMENT_D(A, kNb + 2, 5) = 0.3;
}

struct Pair {
  SUNMatrix Ad, Ab;
  N_Vector y, bd, bb, xd, xb;
  SUNLinearSolver dense, block;
  explicit Pair(SUNContext ctx) {
    y = N_VNew_Serial(kN, ctx);
    bd = N_VClone(y), bb = N_VClone(y), xd = N_VClone(y), xb = N_VClone(y);
    Ad = SUNDenseMatrix(kN, kN, ctx);
    Ab = SUNDenseMatrix(kN, kN, ctx);
    dense = SUNLinSol_Dense(y, Ad, ctx);
    block = sim::detail::block_dense_solver(y, Ab, kNb, ctx);
  }
  ~Pair() {
    SUNLinSolFree(dense);
    SUNLinSolFree(block);
    SUNMatDestroy(Ad);
    SUNMatDestroy(Ab);
    for (N_Vector v : {y, bd, bb, xd, xb}) N_VDestroy(v);
  }
};

bool bits_equal(const double* a, const double* b, long n) { return std::memcmp(a, b, n * sizeof(double)) == 0; }

// Equal as numbers, and bit for bit wherever nonzero: the dense LU writes its zero multipliers below
// the leading block as (±0)·mult, whose sign the block solver, which leaves those entries alone, does
// not reproduce. They multiply nothing that reaches a solution (the solve skips them).
long first_difference(const double* a, const double* b, long n) {
  for (long k = 0; k < n; ++k)
    if (!(a[k] == b[k]) || (a[k] != 0.0 && std::memcmp(&a[k], &b[k], sizeof(double)) != 0)) return k;
  return -1;
}

}  // namespace

SCENARIO("The block dense solver factors and solves exactly as SUNDIALS' dense solver", "[sim][bdf][block_solver]") {
  Sundials s;
  Pair p(s.ctx);
  REQUIRE(p.block != nullptr);
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const bool mess : {false, true}) {
    GIVEN(std::string(mess ? "matrices with a nonzero in the rotor rows' left block (no structure)"
                           : "Newton matrices of the rotor-lag form")) {
      int swapped = 0;
      for (int trial = 0; trial < 200; ++trial) {
        fill(p.Ad, rng, mess);
        SUNMatCopy(p.Ad, p.Ab);
        std::vector<double> A0(SUNDenseMatrix_Data(p.Ad), SUNDenseMatrix_Data(p.Ad) + kN * kN);
        REQUIRE(SUNLinSolSetup(p.dense, p.Ad) == SUNLS_SUCCESS);
        REQUIRE(SUNLinSolSetup(p.block, p.Ab) == SUNLS_SUCCESS);
        REQUIRE(sim::detail::block_dense_solver_used_blocks(p.block) == !mess);  // the branch the case names
        // The factors in place of A: bit for bit (up to the sign of the zeros below the leading block).
        REQUIRE(first_difference(SUNDenseMatrix_Data(p.Ad), SUNDenseMatrix_Data(p.Ab), kN * kN) == -1);
        // The first elimination step swaps rows unless column 0's largest entry is already on top.
        long top = 0;
        for (long i = 1; i < kN; ++i)
          if (std::fabs(A0[i]) > std::fabs(A0[top])) top = i;
        swapped += top != 0;
        for (int rhs = 0; rhs < 3; ++rhs) {
          for (long i = 0; i < kN; ++i) NV_Ith_S(p.bd, i) = NV_Ith_S(p.bb, i) = u(rng) * (i < kNb ? 1.0 : 100.0);
          REQUIRE(SUNLinSolSolve(p.dense, p.Ad, p.xd, p.bd, 0.0) == SUNLS_SUCCESS);
          REQUIRE(SUNLinSolSolve(p.block, p.Ab, p.xb, p.bb, 0.0) == SUNLS_SUCCESS);
          REQUIRE(bits_equal(NV_DATA_S(p.xd), NV_DATA_S(p.xb), kN));
          // And it is a solution: the residual of the original matrix, computed here.
          double worst = 0;
          for (long i = 0; i < kN; ++i) {
            double r = -NV_Ith_S(p.bb, i);
            for (long j = 0; j < kN; ++j) r += A0[i + kN * j] * NV_Ith_S(p.xb, j);
            worst = std::max(worst, std::fabs(r));
          }
          REQUIRE(worst < 1e-9);
        }
      }
      THEN("the first elimination step swapped rows in a good share of the 200 (the pivoting was exercised)") { CHECK(swapped > 40); }
    }
  }
}

SCENARIO("BDF flights with rotor lag are bit-identical with the block and the dense solver", "[sim][bdf][block_solver][rotor]") {
  for (const bool analytic : {true, false}) {
    GIVEN(std::string("the 30 degree recovery with rotor lag on CVODE BDF, ") + (analytic ? "analytic" : "difference-quotient") +
          " Jacobian") {
      json doc = io::load_config_document(std::string(QUADSIM_SOURCE_DIR) + "/configs/tilt30_recovery.json");
      doc["vehicle"]["rotor_dynamics"] = {{"time_constant_up", 0.02}, {"time_constant_down", 0.03}};
      doc["simulation"]["duration"] = 2.0;
      doc["simulation"]["output_rate_hz"] = 400;
      doc["simulation"]["integrator"]["method"] = "bdf";
      io::Config block = io::parse_config(doc, "test");
      block.simulation.integrator.cvode.analytic_jacobian = analytic;
      io::Config dense = block;
      REQUIRE(block.simulation.integrator.cvode.block_linear_solver);  // the default
      dense.simulation.integrator.cvode.block_linear_solver = false;
      sim::TrajectoryLog a, b;
      verify::CheckedSimulator sa(test::checked_model(block)), sb(test::checked_model(dense));
      const auto ra = sa.fly(block.initial_state, &a);
      const auto rb = sb.fly(dense.initial_state, &b);
      THEN("every logged value and the work counters are equal") {
        REQUIRE(ra.status == sim::FlightStatus::Ok);
        REQUIRE(rb.status == sim::FlightStatus::Ok);
        CHECK(a.rows() == b.rows());
        CHECK(ra.integrator.steps == rb.integrator.steps);
        CHECK(ra.integrator.rhs_evals == rb.integrator.rhs_evals);
        CHECK(ra.integrator.steps > 1000);
      }
    }
  }
}
