// Fixed-length replacements for nvector_serial.c (SUNDIALS 6.4.1); see fixed_nvector.hpp for why
// and for the bit-identity contract. Each function mirrors the serial function of the same name:
// same branches, same per-element expression, same summation order. Do not "simplify" an
// expression here (e.g. c*(x+y) into c*x + c*y): that changes the rounding and CVODE's results.
#include "quadsim/sim/fixed_nvector.hpp"

#include <nvector/nvector_serial.h>

#include <cmath>

namespace quadsim::sim {
namespace {

// Every operation is a template on the length N: one instance per plant state size (13, and 17 with
// the rotor speeds), each compiled with its length as a constant.

// Element-wise loops: the arrays of two N_Vectors either are the same array (CVODE's in-place
// operations, e.g. z == x) or do not overlap (each vector owns its data), so element i is read and
// written only at index i and the compiler's runtime overlap checks are dead weight. ivdep drops
// them; the per-element operations, and so the results, are unchanged.
// (GCC's pragma; clang has none with the same meaning and would warn, so there it is empty.)
#if defined(__clang__)
#define QUADSIM_ELEMENTWISE
#else
#define QUADSIM_ELEMENTWISE _Pragma("GCC ivdep")
#endif

inline sunrealtype* data(N_Vector v) { return NV_DATA_S(v); }

// --- private kernels of nvector_serial.c ---------------------------------------------------------
template <int N>
inline void vaxpy(sunrealtype a, N_Vector x, N_Vector y) {  // Vaxpy_Serial: y <- a x + y
  const sunrealtype* xd = data(x);
  sunrealtype* yd = data(y);
  if (a == 1.0) {
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) yd[i] += xd[i];
    return;
  }
  if (a == -1.0) {
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) yd[i] -= xd[i];
    return;
  }
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) yd[i] += a * xd[i];
}

// --- operations ---------------------------------------------------------------------------------
template <int N>
void linear_sum(sunrealtype a, N_Vector x, sunrealtype b, N_Vector y, N_Vector z) {  // N_VLinearSum_Serial
  if (b == 1.0 && z == y) { vaxpy<N>(a, x, y); return; }
  if (a == 1.0 && z == x) { vaxpy<N>(b, y, x); return; }
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  if (a == 1.0 && b == 1.0) {  // VSum
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = xd[i] + yd[i];
    return;
  }
  bool test;
  if ((test = (a == 1.0 && b == -1.0)) || (a == -1.0 && b == 1.0)) {  // VDiff(v2, v1)
    const sunrealtype* v1 = test ? yd : xd;
    const sunrealtype* v2 = test ? xd : yd;
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = v2[i] - v1[i];
    return;
  }
  if ((test = (a == 1.0)) || b == 1.0) {  // VLin1(c, v1, v2)
    const sunrealtype c = test ? b : a;
    const sunrealtype* v1 = test ? yd : xd;
    const sunrealtype* v2 = test ? xd : yd;
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = (c * v1[i]) + v2[i];
    return;
  }
  if ((test = (a == -1.0)) || b == -1.0) {  // VLin2(c, v1, v2)
    const sunrealtype c = test ? b : a;
    const sunrealtype* v1 = test ? yd : xd;
    const sunrealtype* v2 = test ? xd : yd;
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = (c * v1[i]) - v2[i];
    return;
  }
  if (a == b) {  // VScaleSum
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = a * (xd[i] + yd[i]);
    return;
  }
  if (a == -b) {  // VScaleDiff
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = a * (xd[i] - yd[i]);
    return;
  }
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = (a * xd[i]) + (b * yd[i]);
}

template <int N>
void scale(sunrealtype c, N_Vector x, N_Vector z) {  // N_VScale_Serial
  sunrealtype* zd = data(z);
  if (z == x) {  // VScaleBy
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] *= c;
    return;
  }
  const sunrealtype* xd = data(x);
  if (c == 1.0) {
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = xd[i];
  } else if (c == -1.0) {
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = -xd[i];
  } else {
    QUADSIM_ELEMENTWISE
    for (int i = 0; i < N; ++i) zd[i] = c * xd[i];
  }
}

template <int N>
void constant(sunrealtype c, N_Vector z) {
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = c;
}

template <int N>
void prod(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = xd[i] * yd[i];
}

template <int N>
void div(N_Vector x, N_Vector y, N_Vector z) {
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = xd[i] / yd[i];
}

template <int N>
void abs_(N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = std::fabs(xd[i]);
}

template <int N>
void inv(N_Vector x, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = 1.0 / xd[i];
}

template <int N>
void add_const(N_Vector x, sunrealtype b, N_Vector z) {
  const sunrealtype* xd = data(x);
  sunrealtype* zd = data(z);
  QUADSIM_ELEMENTWISE
  for (int i = 0; i < N; ++i) zd[i] = xd[i] + b;
}

template <int N>
sunrealtype dot_prod(N_Vector x, N_Vector y) {  // sequential sum, as in the serial loop
  const sunrealtype* xd = data(x);
  const sunrealtype* yd = data(y);
  sunrealtype sum = 0.0;
  for (int i = 0; i < N; ++i) sum += xd[i] * yd[i];
  return sum;
}

template <int N>
sunrealtype max_norm(N_Vector x) {
  const sunrealtype* xd = data(x);
  sunrealtype max = 0.0;
  for (int i = 0; i < N; ++i)
    if (std::fabs(xd[i]) > max) max = std::fabs(xd[i]);
  return max;
}

template <int N>
sunrealtype wsqr_sum_local(N_Vector x, N_Vector w) {  // N_VWSqrSumLocal_Serial
  const sunrealtype* xd = data(x);
  const sunrealtype* wd = data(w);
  sunrealtype sum = 0.0;
  for (int i = 0; i < N; ++i) {
    const sunrealtype prodi = xd[i] * wd[i];
    sum += prodi * prodi;
  }
  return sum;
}

template <int N>
sunrealtype wrms_norm(N_Vector x, N_Vector w) {  // N_VWrmsNorm_Serial: SUNRsqrt(sum / N)
  const sunrealtype mean = wsqr_sum_local<N>(x, w) / static_cast<sunrealtype>(N);
  return mean <= 0.0 ? 0.0 : std::sqrt(mean);
}

template <int N>
sunrealtype min_(N_Vector x) {
  const sunrealtype* xd = data(x);
  sunrealtype min = xd[0];
  for (int i = 1; i < N; ++i)
    if (xd[i] < min) min = xd[i];
  return min;
}

// --- fused operations: the fallback loops of sundials_nvector.c ----------------------------------
// (A one-pass version of these, element-wise identical, was measured: no fewer instructions, as
// CVODE calls them with 2–4 vectors.)
template <int N>
int linear_combination(int nvec, sunrealtype* c, N_Vector* X, N_Vector z) {
  scale<N>(c[0], X[0], z);
  for (int i = 1; i < nvec; ++i) linear_sum<N>(c[i], X[i], 1.0, z, z);
  return 0;
}

template <int N>
int scale_add_multi(int nvec, sunrealtype* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) linear_sum<N>(a[i], x, 1.0, Y[i], Z[i]);
  return 0;
}

template <int N>
int scale_vector_array(int nvec, sunrealtype* c, N_Vector* X, N_Vector* Z) {
  for (int i = 0; i < nvec; ++i) scale<N>(c[i], X[i], Z[i]);
  return 0;
}

}  // namespace

namespace {
template <int N>
void install(N_Vector_Ops o) {
  o->nvlinearsum = linear_sum<N>;
  o->nvscale = scale<N>;
  o->nvconst = constant<N>;
  o->nvprod = prod<N>;
  o->nvdiv = div<N>;
  o->nvabs = abs_<N>;
  o->nvinv = inv<N>;
  o->nvaddconst = add_const<N>;
  o->nvdotprod = dot_prod<N>;
  o->nvmaxnorm = max_norm<N>;
  o->nvwrmsnorm = wrms_norm<N>;
  o->nvmin = min_<N>;
  o->nvwsqrsumlocal = wsqr_sum_local<N>;
  o->nvdotprodlocal = dot_prod<N>;
  o->nvmaxnormlocal = max_norm<N>;
  o->nvminlocal = min_<N>;
  o->nvlinearcombination = linear_combination<N>;
  o->nvscaleaddmulti = scale_add_multi<N>;
  o->nvscalevectorarray = scale_vector_array<N>;
}
}  // namespace

bool install_fixed_length_ops(N_Vector v) {
  if (v == nullptr || v->ops == nullptr || N_VGetVectorID(v) != SUNDIALS_NVEC_SERIAL) return false;
  const sunindextype n = NV_LENGTH_S(v);
  if (n == kFixedLength)
    install<kFixedLength>(v->ops);
  else if (n == kFixedLengthExtended)
    install<kFixedLengthExtended>(v->ops);
  else
    return false;
  return true;
}

}  // namespace quadsim::sim
