// See block_dense_solver.hpp. The loops are SUNDIALS 6.4's SUNDlsMat_denseGETRF / denseGETRS
// (src/sundials/sundials_dense.c) with the row ranges cut where the entries are known zeros.
#include "block_dense_solver.hpp"

#include <sundials/sundials_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <cmath>
#include <new>
#include <vector>

namespace quadsim::sim::detail {
namespace {

struct Content {
  sunindextype n = 0, nb = 0;  // size, and rows/columns of the leading block
  std::vector<sunindextype> pivots;
  bool blocks = false;  // the last setup used the structure
  long last_flag = 0;
};

Content& content(SUNLinearSolver S) { return *static_cast<Content*>(S->content); }

// Rows nb..n−1: zero in columns 0..nb−1, and zero off the diagonal in columns nb..n−1.
bool has_structure(realtype** a, sunindextype n, sunindextype nb) {
  for (sunindextype j = 0; j < n; ++j)
    for (sunindextype i = nb; i < n; ++i)
      if (i != j && a[j][i] != 0.0) return false;
  return true;
}

// denseGETRF for the structure: elimination steps k < nb touch rows ≤ nb−1 only (the rows below hold
// zeros in column k, so their multipliers are zero and the dense solver's updates leave them as they
// are); steps k ≥ nb have nothing below the diagonal and a zero row k right of it.
long block_getrf(realtype** a, sunindextype n, sunindextype nb, sunindextype* p) {
  for (sunindextype k = 0; k < nb; ++k) {
    realtype* col_k = a[k];
    sunindextype l = k;
    for (sunindextype i = k + 1; i < nb; ++i)
      if (std::fabs(col_k[i]) > std::fabs(col_k[l])) l = i;
    p[k] = l;
    if (col_k[l] == 0.0) return k + 1;
    if (l != k)
      for (sunindextype i = 0; i < n; ++i) {
        const realtype t = a[i][l];
        a[i][l] = a[i][k];
        a[i][k] = t;
      }
    const realtype mult = 1.0 / col_k[k];
    for (sunindextype i = k + 1; i < nb; ++i) col_k[i] *= mult;
    for (sunindextype j = k + 1; j < n; ++j) {
      realtype* col_j = a[j];
      const realtype a_kj = col_j[k];
      if (a_kj != 0.0)
        for (sunindextype i = k + 1; i < nb; ++i) col_j[i] -= a_kj * col_k[i];
    }
  }
  for (sunindextype k = nb; k < n; ++k) {
    p[k] = k;
    if (a[k][k] == 0.0) return k + 1;
  }
  return 0;
}

// denseGETRS for the structure: no permutation past nb, forward elimination only within the leading
// block (the multipliers below it are zero), back substitution of a diagonal row k ≥ nb only into
// the rows above nb.
void block_getrs(realtype** a, sunindextype n, sunindextype nb, const sunindextype* p, realtype* b) {
  for (sunindextype k = 0; k < nb; ++k) {
    const sunindextype pk = p[k];
    if (pk != k) {
      const realtype t = b[k];
      b[k] = b[pk];
      b[pk] = t;
    }
  }
  for (sunindextype k = 0; k + 1 < nb; ++k) {
    const realtype* col_k = a[k];
    for (sunindextype i = k + 1; i < nb; ++i) b[i] -= col_k[i] * b[k];
  }
  for (sunindextype k = n - 1; k > 0; --k) {
    const realtype* col_k = a[k];
    b[k] /= col_k[k];
    for (sunindextype i = 0; i < std::min(k, nb); ++i) b[i] -= col_k[i] * b[k];
  }
  b[0] /= a[0][0];
}

SUNLinearSolver_Type get_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID get_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int initialize(SUNLinearSolver S) {
  content(S).last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

int setup(SUNLinearSolver S, SUNMatrix A) {
  Content& c = content(S);
  if (!A || SUNMatGetID(A) != SUNMATRIX_DENSE || SUNDenseMatrix_Rows(A) != c.n || SUNDenseMatrix_Columns(A) != c.n) {
    c.last_flag = SUNLS_ILL_INPUT;
    return SUNLS_ILL_INPUT;
  }
  realtype** a = SUNDenseMatrix_Cols(A);
  c.blocks = has_structure(a, c.n, c.nb);
  c.last_flag = c.blocks ? block_getrf(a, c.n, c.nb, c.pivots.data()) : SUNDlsMat_denseGETRF(a, c.n, c.n, c.pivots.data());
  return c.last_flag > 0 ? SUNLS_LUFACT_FAIL : SUNLS_SUCCESS;
}

int solve(SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, realtype /*tol*/) {
  Content& c = content(S);
  if (!A || !x || !b) return SUNLS_MEM_NULL;
  N_VScale(1.0, b, x);
  realtype* xd = N_VGetArrayPointer(x);
  realtype** a = SUNDenseMatrix_Cols(A);
  if (c.blocks)
    block_getrs(a, c.n, c.nb, c.pivots.data(), xd);
  else
    SUNDlsMat_denseGETRS(a, c.n, c.pivots.data(), xd);
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}

sunindextype last_flag(SUNLinearSolver S) { return content(S).last_flag; }

int space(SUNLinearSolver S, long* lenrw, long* leniw) {
  *lenrw = 0;
  *leniw = 2 + static_cast<long>(content(S).n);
  return SUNLS_SUCCESS;
}

int free_solver(SUNLinearSolver S) {
  if (!S) return SUNLS_SUCCESS;
  delete static_cast<Content*>(S->content);
  S->content = nullptr;
  SUNLinSolFreeEmpty(S);
  return SUNLS_SUCCESS;
}

}  // namespace

SUNLinearSolver block_dense_solver(N_Vector y, SUNMatrix A, long leading, SUNContext ctx) {
  if (!y || !A || SUNMatGetID(A) != SUNMATRIX_DENSE) return nullptr;
  const sunindextype n = SUNDenseMatrix_Rows(A);
  if (SUNDenseMatrix_Columns(A) != n || N_VGetLength(y) != n || leading < 1 || leading > n) return nullptr;
  SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
  if (!S) return nullptr;
  S->ops->gettype = get_type;
  S->ops->getid = get_id;
  S->ops->initialize = initialize;
  S->ops->setup = setup;
  S->ops->solve = solve;
  S->ops->lastflag = last_flag;
  S->ops->space = space;
  S->ops->free = free_solver;
  auto* c = new (std::nothrow) Content;
  if (!c) {
    SUNLinSolFreeEmpty(S);
    return nullptr;
  }
  c->n = n;
  c->nb = static_cast<sunindextype>(leading);
  c->pivots.assign(static_cast<std::size_t>(n), 0);
  S->content = c;
  return S;
}

bool block_dense_solver_used_blocks(SUNLinearSolver S) { return S && S->content && content(S).blocks; }

}  // namespace quadsim::sim::detail
