// Rigorous definiteness and infeasibility proofs of MODEL.md section 7.
//
// Everything a proof relies on is either an exact floating-point fact or a quantity bounded
// in the safe direction by the directed-rounding helpers below. They need IEEE binary64 in
// round-to-nearest (the default) and no value-changing optimisation (-ffast-math would void
// the proofs; FMA contraction is harmless: it removes roundings, it never adds any).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"
#include "helisynth/verify.hpp"
#include "format.hpp"

namespace helisynth {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnitRoundoff = 0x1p-53;                             // u
constexpr double kEta = std::numeric_limits<double>::denorm_min();  // 2^-1074
// From this magnitude down, the rounding error of a product, quotient or square root may
// not be representable, so the helpers below widen by one ulp without looking at its sign.
constexpr double kTiny = 0x1p-900;

std::string sci(double v) { return detail::sci6(v); }

double next_up(double x) { return std::nextafter(x, kInf); }

// Directed rounding from round-to-nearest: compute fl(a op b), recover the sign of the exact
// error with an error-free transformation, and step one ulp only when fl went the wrong way.
// Exact operations stay exact (1 * 1 - 1 is exactly 0), which the infinite-radius case of
// prove_infeasible relies on. next_up of a nearest-rounded result is >= the exact value in
// every case, including gradual underflow, which is why it is the fallback.

double add_up(double a, double b) {
  const double s = a + b;
  if (!std::isfinite(s)) return s;
  const double bv = s - a;
  const double err = (a - (s - bv)) + (b - bv);  // TwoSum: a + b = s + err exactly
  return err > 0.0 ? next_up(s) : s;
}
double add_down(double a, double b) { return -add_up(-a, -b); }

double mul_up(double a, double b) {
  const double p = a * b;
  if (!std::isfinite(p) || a == 0.0 || b == 0.0) return p;
  if (std::fabs(p) < kTiny) return next_up(p);
  return std::fma(a, b, -p) > 0.0 ? next_up(p) : p;  // fma gives ab - p exactly here
}
double mul_down(double a, double b) { return -mul_up(-a, b); }

double div_up(double a, double b) {  // b finite and nonzero
  const double q = a / b;
  if (!std::isfinite(q) || a == 0.0) return q;
  if (std::fabs(q) < kTiny || std::fabs(a) < kTiny) return next_up(q);
  const double r = std::fma(-q, b, a);  // a - qb exactly; a/b - q = r/b
  return (r != 0.0 && ((r > 0.0) == (b > 0.0))) ? next_up(q) : q;
}
double div_down(double a, double b) { return -div_up(-a, b); }

double sqrt_up(double x) {
  const double s = std::sqrt(x);
  if (!std::isfinite(s) || x <= 0.0) return s;
  if (x < kTiny) return next_up(s);
  return std::fma(-s, s, x) > 0.0 ? next_up(s) : s;
}

/// gamma_k = k u / (1 - k u) (Higham eq. (3.8)), rounded up.
double gamma_up(Index k) {
  const double ku = static_cast<double>(k) * kUnitRoundoff;  // exact for k < 2^53
  return div_up(ku, add_down(1.0, -ku));
}

/// Upper bound on sum_ij X_ij^2.
double frobenius_sq_up(const MatrixXd& X) {
  double s = 0.0;
  for (Index j = 0; j < X.cols(); ++j)
    for (Index i = 0; i < X.rows(); ++i) s = add_up(s, mul_up(X(i, j), X(i, j)));
  return s;
}

/// Textbook Cholesky C = R^T R (Higham Algorithm 10.2), R upper triangular. Own loop rather
/// than Eigen::LLT: Thm 10.3 is proved for exactly this recurrence (each r_ij from one inner
/// product, divided by r_ii; r_jj = sqrt of one inner product), whereas LLT switches to a
/// blocked algorithm with vectorised kernels for which no constant is stated; and a pivot that
/// is not strictly positive must stop the factorisation, not be returned as NaN.
/// Reads the upper triangle of C. Returns false on a pivot <= 0 or a non-finite value.
bool cholesky_upper(const MatrixXd& C, MatrixXd& R) {
  const Index m = C.rows();
  R = MatrixXd::Zero(m, m);
  for (Index j = 0; j < m; ++j) {
    for (Index i = 0; i < j; ++i) {
      double s = C(i, j);
      for (Index k = 0; k < i; ++k) s -= R(k, i) * R(k, j);
      R(i, j) = s / R(i, i);
      if (!std::isfinite(R(i, j))) return false;
    }
    double s = C(j, j);
    for (Index k = 0; k < j; ++k) s -= R(k, j) * R(k, j);
    if (!(s > 0.0) || !std::isfinite(s)) return false;
    R(j, j) = std::sqrt(s);
  }
  return true;
}

DefinitenessProof not_proven(std::string detail) {
  DefinitenessProof p;
  p.detail = std::move(detail);
  return p;
}

}  // namespace

// The chain of inequalities, with B the symmetric matrix read from the lower triangle of A
// (and E_B the matching bound, so |A_true - B| <= E_B entrywise when A_true is symmetric):
//   lambda_min(A_true) >= lambda_min(B) - ||E_B||_F                                   (Weyl)
//   B - cI = C + diag(d),  C = fl(B - cI),  d_i the exact TwoSum error of b_ii - c:
//       lambda_min(B - cI) >= lambda_min(C) + min_i d_i
//   Cholesky of C completes with R:  C + dC = R^T R (Higham Thm 10.3), so
//       lambda_min(C) >= -||dC||_2 >= -gamma_{m+1} ||R||_F^2 - m (m + max_i r_ii) eta.
// The last term covers gradual underflow, which Thm 10.3 excludes (Rump, BIT 2006, also adds
// such a term): each product and the division by r_ii in the recurrence for r_ij may add an
// absolute error eta/2 besides the relative one, at most (m + r_ii) eta per entry after the
// (1 + gamma) amplification, so at most m (m + max r_ii) eta in the 2-norm. It is far below
// the other terms unless the matrix itself lives near the underflow threshold.
DefinitenessProof prove_positive_definite(const MatrixXd& A, const MatrixXd& entry_error) {
  const Index m = A.rows();
  if (A.cols() != m) return not_proven("matrix is " + std::to_string(A.rows()) + "x" +
                                       std::to_string(A.cols()) + ", not square");
  if (m == 0) return not_proven("empty matrix");
  if (entry_error.rows() != m || entry_error.cols() != m)
    return not_proven("entry_error is " + std::to_string(entry_error.rows()) + "x" +
                      std::to_string(entry_error.cols()) + ", matrix is " +
                      std::to_string(m) + "x" + std::to_string(m));
  if (!A.allFinite()) return not_proven("matrix has a non-finite entry");
  if (!entry_error.allFinite()) return not_proven("entry_error has a non-finite entry");
  if ((entry_error.array() < 0.0).any()) return not_proven("entry_error has a negative entry");

  const MatrixXd B = A.selfadjointView<Eigen::Lower>();
  const MatrixXd EB = entry_error.selfadjointView<Eigen::Lower>();
  const double entry_term = sqrt_up(frobenius_sq_up(EB));

  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(B, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) return not_proven("eigenvalue estimate did not converge");
  const double lambda_est = eig.eigenvalues()(0);
  if (!(lambda_est > 0.0))
    return not_proven("estimated lambda_min = " + sci(lambda_est) + " is not positive");

  const double gamma = gamma_up(m + 1);
  // A shift close to lambda_est gives the best bound when Cholesky still completes; fall back
  // to smaller ones when the estimate is too optimistic. Once Cholesky completes, a smaller
  // shift cannot help: the rounding terms barely depend on c.
  for (const double fraction : {1.0 - 0x1p-20, 0.999, 0.99, 0.9, 0.5, 0.1, 0.01}) {
    const double c = fraction * lambda_est;  // c is whatever double this gives; it is exact
    if (!(c > 0.0)) break;
    MatrixXd C = B;
    double shift_term = 0.0;  // max(0, -min_i d_i)
    for (Index i = 0; i < m; ++i) {
      const double b = B(i, i);
      const double s = b - c;
      const double bv = s - b;
      const double d = (b - (s - bv)) + (-c - bv);  // TwoSum: (b - c) = s + d exactly
      C(i, i) = s;
      shift_term = std::max(shift_term, -d);
    }
    MatrixXd R;
    if (!cholesky_upper(C, R)) continue;

    double r_max = 0.0;
    for (Index i = 0; i < m; ++i) r_max = std::max(r_max, R(i, i));
    const double md = static_cast<double>(m);
    const double cholesky_term = mul_up(gamma, frobenius_sq_up(R));
    const double underflow_term = mul_up(mul_up(md, add_up(md, r_max)), kEta);
    const double total =
        add_up(add_up(add_up(cholesky_term, underflow_term), shift_term), entry_term);
    const double bound = add_down(c, -total);

    DefinitenessProof proof;
    proof.shift = c;
    proof.lower_bound = bound;
    const std::string terms = "shift c = " + sci(c) + ", Cholesky rounding " +
                              sci(cholesky_term) + ", shift rounding " + sci(shift_term) +
                              ", entry error " + sci(entry_term);
    if (bound > 0.0) {
      proof.proven = true;
      proof.detail = "lambda_min >= " + sci(bound) + " (" + terms + ")";
    } else {
      proof.detail = "Cholesky of A - cI completed but the rounding terms exceed the shift: "
                     "bound " + sci(bound) + " <= 0 (" + terms + ")";
    }
    return proof;
  }
  return not_proven("Cholesky of A - cI failed for every shift tried (estimated lambda_min = " +
                    sci(lambda_est) + ")");
}

// Weak duality for the blocks F_k(x) = F_k0 + sum_i x_i F_ki <= 0: for Z_k >= 0 and
// F_k(x) <= 0 each <Z_k, F_k(x)> <= 0, so
//   0 >= sum_k <Z_k, F_k(x)> = c0 + sum_i x_i r_i >= c0 - |x|_inf sum_i |r_i|.
// With c0 > 0 that is impossible for |x|_inf < c0 / sum|r_i|; at |x|_inf = c0 / sum|r_i| it is
// impossible when every F_k(x) is negative definite (then some <Z_k, F_k(x)> < 0, as Z != 0).
// c0 and the r_i are bounded with directed rounding, so radius is a proven value.
DualProof prove_infeasible(const Lmi& lmi, const std::vector<MatrixXd>& Z) {
  DualProof out;
  const std::size_t nblocks = lmi.blocks.size();
  if (Z.size() != nblocks) {
    out.detail = std::to_string(Z.size()) + " dual matrices for " + std::to_string(nblocks) +
                 " blocks";
    return out;
  }

  std::size_t nvars = static_cast<std::size_t>(std::max(lmi.variables.count, 0));
  for (std::size_t k = 0; k < nblocks; ++k) {
    const AffineBlock& blk = lmi.blocks[k];
    const MatrixXd& Zk = Z[k];
    const std::string where = "block " + std::to_string(k) + " (" + blk.name + ")";
    const Index sz = blk.size;
    if (Zk.rows() != sz || Zk.cols() != sz || blk.F0.rows() != sz || blk.F0.cols() != sz) {
      out.detail = where + ": Z is " + std::to_string(Zk.rows()) + "x" +
                   std::to_string(Zk.cols()) + ", block size " + std::to_string(sz);
      return out;
    }
    if (!Zk.allFinite() || !blk.F0.allFinite()) {
      out.detail = where + ": non-finite entry in Z or F0";
      return out;
    }
    for (const auto& Fi : blk.F)
      for (const SymEntry& e : Fi)
        if (e.row < 0 || e.row >= sz || e.col < 0 || e.col >= sz || !std::isfinite(e.value)) {
          out.detail = where + ": coefficient entry out of range or non-finite";
          return out;
        }
    nvars = std::max(nvars, blk.F.size());
  }

  // Z_k >= 0: exactly zero, or proven positive definite (Z holds exact doubles: no entry
  // error). A semidefinite but singular Z_k is not provable this way; the dual generator must
  // hand over a definite one (mu S^-1 at a central point is).
  std::string psd_failure;
  for (std::size_t k = 0; k < nblocks && psd_failure.empty(); ++k) {
    const MatrixXd& Zk = Z[k];
    const std::string where = "block " + std::to_string(k) + " (" + lmi.blocks[k].name + ")";
    if (Zk != Zk.transpose()) {
      psd_failure = where + ": Z is not exactly symmetric";
    } else if (!Zk.isZero(0.0)) {
      const DefinitenessProof p = prove_positive_definite(Zk, MatrixXd::Zero(Zk.rows(), Zk.cols()));
      if (!p.proven) psd_failure = where + ": Z not proven positive semidefinite: " + p.detail;
    }
  }

  // c0 = sum_k <Z_k, F_k0>, rounded down.
  double c0 = 0.0;
  for (std::size_t k = 0; k < nblocks; ++k) {
    const MatrixXd& F0 = lmi.blocks[k].F0;
    for (Index j = 0; j < F0.cols(); ++j)
      for (Index i = 0; i < F0.rows(); ++i) c0 = add_down(c0, mul_down(Z[k](i, j), F0(i, j)));
  }

  // r_i = sum_k <Z_k, F_ki> enclosed in [lo, hi]; |r_i| <= max(|lo|, |hi|).
  double residual = 0.0;
  for (std::size_t i = 0; i < nvars; ++i) {
    double lo = 0.0, hi = 0.0;
    for (std::size_t k = 0; k < nblocks; ++k) {
      const AffineBlock& blk = lmi.blocks[k];
      if (i >= blk.F.size()) continue;
      for (const SymEntry& e : blk.F[i]) {
        const double z = Z[k](e.row, e.col);
        lo = add_down(lo, mul_down(z, e.value));
        hi = add_up(hi, mul_up(z, e.value));
      }
    }
    residual = add_up(residual, std::max(std::fabs(lo), std::fabs(hi)));
  }

  out.objective_lower = c0;
  out.residual_l1_upper = residual;
  if (!psd_failure.empty()) {
    out.detail = psd_failure;
    return out;
  }
  if (!(c0 > 0.0)) {
    out.detail = "sum_k <Z_k, F_k0> >= " + sci(c0) + " is not proven positive";
    return out;
  }
  if (!std::isfinite(residual)) {
    out.detail = "residual bound is not finite";
    return out;
  }
  out.radius = residual == 0.0 ? kInf : div_down(c0, residual);
  out.proven = true;
  out.detail = "no x with |x|_inf <= " + sci(out.radius) +
               " makes every block negative definite (sum <Z,F0> >= " + sci(c0) +
               ", sum |r_i| <= " + sci(residual) + ")";
  return out;
}

}  // namespace helisynth
