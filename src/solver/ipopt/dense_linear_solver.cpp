// Dense LDL^T / Cholesky under the MA27 calling convention (see dense_linear_solver.hpp).
#include "solver/ipopt/dense_linear_solver.hpp"

#include <HSLLoader.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>
#include <type_traits>
#include <vector>

#include "solver/lapack.hpp"

namespace helisynth::detail {
namespace {

static_assert(std::is_same_v<fortran_int, FORTRAN_INTEGER_TYPE>, "the MA27 integers are Ipopt's Fortran integers");

constexpr fortran_int kCholesky = 0;
constexpr fortran_int kBunchKaufman = 1;
constexpr fortran_int kHeader = 3;  // IW[0] = nz, IW[1] = method, IW[2] = n

long long factor_size(fortran_int n) { return static_cast<long long>(n) * n; }

// The lower triangle of the summed triplets into the column-major n x n block F.
void assemble(fortran_int n, fortran_int nz, const fortran_int* irn, const fortran_int* icn, const double* a,
              double* F) {
  std::fill(F, F + factor_size(n), 0.0);
  for (fortran_int k = 0; k < nz; ++k) {
    fortran_int i = irn[k] - 1;
    fortran_int j = icn[k] - 1;
    if (i < j) std::swap(i, j);
    F[i + static_cast<std::ptrdiff_t>(j) * n] += a[k];
  }
}

// Negative eigenvalues and rank of the Bunch-Kaufman D (dsytrf, lower): a 1 x 1 pivot where
// ipiv[k] > 0, a 2 x 2 block on rows k, k+1 where ipiv[k] = ipiv[k+1] < 0.
void inertia(fortran_int n, const double* F, const int* ipiv, fortran_int& negative, fortran_int& rank) {
  negative = 0;
  rank = 0;
  for (fortran_int k = 0; k < n; ++k) {
    const double d = F[k + static_cast<std::ptrdiff_t>(k) * n];
    if (ipiv[k] > 0 || k + 1 == n) {
      if (d < 0.0) ++negative;
      if (d != 0.0) ++rank;
      continue;
    }
    const double b = F[(k + 1) + static_cast<std::ptrdiff_t>(k) * n];
    const double c = F[(k + 1) + static_cast<std::ptrdiff_t>(k + 1) * n];
    const double det = d * c - b * b;  // dsytrf's 2 x 2 blocks have det < 0 (one of each sign)
    if (det < 0.0) {
      negative += 1;
      rank += 2;
    } else if (det > 0.0) {
      negative += (d + c < 0.0) ? 2 : 0;
      rank += 2;
    } else {
      negative += (d + c < 0.0) ? 1 : 0;
      rank += (d + c != 0.0) ? 1 : 0;
    }
    ++k;
  }
}

}  // namespace

void register_dense_linear_solver() {
  static std::once_flag once;
  std::call_once(once, [] { LSL_setMA27(&dense_ma27ad, &dense_ma27bd, &dense_ma27cd, &dense_ma27id); });
}

void dense_ma27id(fortran_int* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

void dense_ma27ad(fortran_int* n, fortran_int* nz, const fortran_int* irn, const fortran_int* icn, fortran_int*,
                  fortran_int*, fortran_int*, fortran_int*, fortran_int* nsteps, fortran_int*, fortran_int*, double*,
                  fortran_int* info, double* ops) {
  std::fill(info, info + 20, 0);
  *nsteps = 1;
  *ops = static_cast<double>(*n) * *n * *n / 3.0;
  for (fortran_int k = 0; k < *nz; ++k) {
    if (irn[k] < 1 || irn[k] > *n || icn[k] < 1 || icn[k] > *n) {
      info[0] = 1;
      info[1] = k + 1;
      return;
    }
  }
  const long long la = *nz + factor_size(*n);
  if (la > static_cast<long long>(std::numeric_limits<fortran_int>::max())) {
    info[0] = -4;  // cannot be addressed with Fortran integers
    return;
  }
  info[4] = static_cast<fortran_int>(la);
  info[5] = kHeader + *n;
}

void dense_ma27bd(fortran_int* n, fortran_int* nz, const fortran_int* irn, const fortran_int* icn, double* a,
                  fortran_int* la, fortran_int* iw, fortran_int* liw, fortran_int*, fortran_int*, fortran_int* maxfrt,
                  fortran_int*, fortran_int*, double*, fortran_int* info) {
  std::fill(info, info + 20, 0);
  const fortran_int N = *n;
  if (*liw < kHeader + N) {
    info[0] = -3;
    info[1] = kHeader + N;
    return;
  }
  if (static_cast<long long>(*la) < *nz + factor_size(N)) {
    info[0] = -4;
    info[1] = static_cast<fortran_int>(*nz + factor_size(N));
    return;
  }
  *maxfrt = std::max<fortran_int>(N, 1);
  double* F = a + *nz;
  int* ipiv = iw + kHeader;
  iw[0] = *nz;
  iw[2] = N;
  info[8] = static_cast<fortran_int>(factor_size(N));
  info[9] = kHeader + N;
  if (N == 0) {
    iw[1] = kCholesky;
    return;
  }
  const char lower = 'L';
  int status = 0;
  assemble(N, *nz, irn, icn, a, F);
  dpotrf_(&lower, &N, F, &N, &status, 1);
  if (status == 0) {
    iw[1] = kCholesky;
    info[14] = 0;
    return;
  }
  // Not positive definite: the inertia decides what Ipopt does next.
  assemble(N, *nz, irn, icn, a, F);
  int lwork = -1;
  double query = 0.0;
  dsytrf_(&lower, &N, F, &N, ipiv, &query, &lwork, &status, 1);
  lwork = std::max(1, static_cast<int>(query));
  std::vector<double> work(static_cast<std::size_t>(lwork));
  dsytrf_(&lower, &N, F, &N, ipiv, work.data(), &lwork, &status, 1);
  iw[1] = kBunchKaufman;
  fortran_int negative = 0;
  fortran_int rank = 0;
  inertia(N, F, ipiv, negative, rank);
  info[14] = negative;
  if (status > 0 || rank < N) {  // an exactly zero pivot: singular
    info[0] = 3;
    info[1] = rank;
  }
}

void dense_ma27cd(fortran_int* n, double* a, fortran_int*, fortran_int* iw, fortran_int*, double*, fortran_int*,
                  double* rhs, fortran_int*, fortran_int*, fortran_int*, double*) {
  const fortran_int N = *n;
  if (N == 0) return;
  const double* F = a + iw[0];
  const char lower = 'L';
  const int one = 1;
  int status = 0;
  if (iw[1] == kCholesky)
    dpotrs_(&lower, &N, &one, F, &N, rhs, &N, &status, 1);
  else
    dsytrs_(&lower, &N, &one, F, &N, iw + kHeader, rhs, &N, &status, 1);
}

}  // namespace helisynth::detail
