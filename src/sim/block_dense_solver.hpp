// A dense LU linear solver for BDF's Newton matrix M = I − γJ that skips the zero block of the
// rotor-lag plant (model/rotor_lag_plant.hpp). Private to sim (integrator.cpp).
//
// With rotor states the 17×17 Jacobian has the form [[A, B], [0, D]]: the rigid body's 13 rows see
// the rotor speeds (thrust, torque, gyroscopic term), but the four rotor rows Ω̇_i = (Ω_cmd,i − Ω_i)/τ
// see only their own Ω_i (D diagonal, the command is held). SUNDIALS' dense solver factors all 17
// rows: in its partial-pivoting LU the zero rows are never chosen as pivots and every operation on
// them is a multiply by zero. This solver does exactly SUNDlsMat_denseGETRF / denseGETRS's operations
// on the other entries, in the same order, and leaves out those on the zero block: the factors and
// solutions are the dense solver's bit for bit (tested on random matrices and whole BDF flights;
// the only possible difference is the sign of an exact zero) with about 40 % fewer operations in the
// factorisation and 25 % fewer in each solve. Each setup checks the structure (the lower-left block
// exactly zero, D diagonal) and factors the whole matrix as the dense solver does when it is not there,
// so the solver is right for any matrix.
#pragma once

#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

namespace quadsim::sim::detail {

/// A SUNLinearSolver (direct, matrix-based) for the n×n dense matrix A (SUNDenseMatrix, n = length of
/// y) whose rows `leading`..n−1 are expected to be zero left of the diagonal block and that block
/// diagonal. Precondition: 0 < leading ≤ n. Returns nullptr on allocation failure. Free with
/// SUNLinSolFree.
SUNLinearSolver block_dense_solver(N_Vector y, SUNMatrix A, long leading, SUNContext ctx);

/// Whether the last setup of a block_dense_solver found the structure (true) or factored the whole
/// matrix (false). For tests.
bool block_dense_solver_used_blocks(SUNLinearSolver S);

}  // namespace quadsim::sim::detail
