// Rigorous definiteness and infeasibility proofs of MODEL.md section 7.
//
// Everything a proof relies on is either an exact floating-point fact or a quantity bounded
// in the safe direction by the directed-rounding helpers of directed_rounding.hpp.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"
#include "helisynth/verify.hpp"
#include "proof/directed_rounding.hpp"
#include "formats/format.hpp"

namespace helisynth {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;

using detail::add_down;
using detail::add_up;
using detail::div_down;
using detail::div_up;
using detail::gamma_up;
using detail::kEta;
using detail::kInf;
using detail::mul_down;
using detail::mul_up;
using detail::sqrt_up;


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

// lambda_min(A_true) <= v^T A_true v / v^T v for any v != 0 (Rayleigh), and
// v^T A_true v <= fl(v^T B v) + gamma_{2m} |v|^T |B| |v| + |v|^T E_B |v|: v^T (B v) formed as
// m row sums and one outer sum passes each term v_i b_ij v_j through at most 2m roundings
// (Higham Lemma 3.1). The two magnitudes have nonnegative terms, so rounding every step up
// bounds them. Infinite when the bound cannot be formed.
double rayleigh_upper(const MatrixXd& B, const MatrixXd& EB, const Eigen::VectorXd& v) {
  const Index m = B.rows();
  double quad = 0.0, magnitude = 0.0, entry = 0.0;
  for (Index i = 0; i < m; ++i) {
    double row = 0.0, row_mag = 0.0, row_err = 0.0;
    for (Index j = 0; j < m; ++j) {
      row += B(i, j) * v(j);
      row_mag = add_up(row_mag, mul_up(std::fabs(B(i, j)), std::fabs(v(j))));
      row_err = add_up(row_err, mul_up(EB(i, j), std::fabs(v(j))));
    }
    quad += v(i) * row;
    magnitude = add_up(magnitude, mul_up(std::fabs(v(i)), row_mag));
    entry = add_up(entry, mul_up(std::fabs(v(i)), row_err));
  }
  const double numerator = add_up(add_up(quad, mul_up(gamma_up(2 * m), magnitude)), entry);
  double den_lo = 0.0, den_hi = 0.0;
  for (Index i = 0; i < m; ++i) {
    den_lo = add_down(den_lo, mul_down(v(i), v(i)));
    den_hi = add_up(den_hi, mul_up(v(i), v(i)));
  }
  if (!std::isfinite(numerator) || !(den_lo > 0.0) || !std::isfinite(den_hi)) return kInf;
  return numerator >= 0.0 ? div_up(numerator, den_lo) : div_up(numerator, den_hi);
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

  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(B);
  if (eig.info() != Eigen::Success) return not_proven("eigenvalue estimate did not converge");
  const double lambda_est = eig.eigenvalues()(0);
  const double upper = rayleigh_upper(B, EB, eig.eigenvectors().col(0));
  if (!(lambda_est > 0.0))
    return not_proven("estimated lambda_min = " + detail::sci6(lambda_est) + " is not positive");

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
    proof.upper_bound = upper;
    proof.lower_bound = bound;
    const std::string terms = "shift c = " + detail::sci6(c) + ", Cholesky rounding " +
                              detail::sci6(cholesky_term) + ", shift rounding " + detail::sci6(shift_term) +
                              ", entry error " + detail::sci6(entry_term);
    if (bound > 0.0) {
      proof.proven = true;
      proof.detail = "lambda_min >= " + detail::sci6(bound) + " (" + terms + ")";
    } else {
      proof.detail = "Cholesky of A - cI completed but the rounding terms exceed the shift: "
                     "bound " + detail::sci6(bound) + " <= 0 (" + terms + ")";
    }
    return proof;
  }
  return not_proven("Cholesky of A - cI failed for every shift tried (estimated lambda_min = " +
                    detail::sci6(lambda_est) + ")");
}

// Weak duality for the blocks F_k(x) = F_k0 + sum_i x_i F_ki <= 0: for Z_k >= 0 and
// F_k(x) <= 0 each <Z_k, F_k(x)> <= 0, so
//   0 >= sum_k <Z_k, F_k(x)> = c0 + sum_i x_i r_i >= c0 - |x|_inf sum_i |r_i|.
// With c0 > 0 that is impossible for |x|_inf < c0 / sum|r_i|; at |x|_inf = c0 / sum|r_i| it is
// impossible when every F_k(x) is negative definite (then some <Z_k, F_k(x)> < 0, as Z != 0).
// c0 and the r_i are bounded with directed rounding, so radius is a proven value.
//
// When F_k0 and the F_ki were formed with rounding (F0_error[k] bounds |F_k0,true - F_k0|
// entrywise, coefficient_rtol bounds |F_ki,true - F_ki| / |F_ki| entrywise), the same
// inequality holds for the true data with c0 lowered by sum_k <|Z_k|, F0_error[k]> and each
// |r_i| raised by coefficient_rtol sum_k <|Z_k|, |F_ki|>.
namespace {

// What is wrong with the shapes or values of a dual point (empty when nothing); `nvars` gets
// the number of variables the blocks' coefficients reach.
std::string dual_shape_error(const Lmi& lmi, const std::vector<MatrixXd>& Z, const std::vector<MatrixXd>& F0_error,
                             double coefficient_rtol, std::size_t& nvars) {
  const std::size_t nblocks = lmi.blocks.size();
  if (Z.size() != nblocks)
    return std::to_string(Z.size()) + " dual matrices for " + std::to_string(nblocks) + " blocks";
  if (!F0_error.empty() && F0_error.size() != nblocks)
    return std::to_string(F0_error.size()) + " F0 error bounds for " + std::to_string(nblocks) + " blocks";
  if (!(coefficient_rtol >= 0.0) || !std::isfinite(coefficient_rtol)) return "coefficient_rtol must be finite and >= 0";
  nvars = static_cast<std::size_t>(std::max(lmi.variables.count, 0));
  for (std::size_t k = 0; k < nblocks; ++k) {
    const AffineBlock& blk = lmi.blocks[k];
    const MatrixXd& Zk = Z[k];
    const std::string where = "block " + std::to_string(k) + " (" + blk.name + ")";
    const Index sz = blk.size;
    if (Zk.rows() != sz || Zk.cols() != sz || blk.F0.rows() != sz || blk.F0.cols() != sz)
      return where + ": Z is " + std::to_string(Zk.rows()) + "x" + std::to_string(Zk.cols()) + ", block size " +
             std::to_string(sz);
    if (!Zk.allFinite() || !blk.F0.allFinite()) return where + ": non-finite entry in Z or F0";
    if (!F0_error.empty() && (F0_error[k].rows() != sz || F0_error[k].cols() != sz || !F0_error[k].allFinite() ||
                              (F0_error[k].array() < 0.0).any()))
      return where + ": F0 error bound is not a finite nonnegative " + std::to_string(sz) + "x" + std::to_string(sz) +
             " matrix";
    for (const auto& Fi : blk.F)
      for (const SymEntry& e : Fi)
        if (e.row < 0 || e.row >= sz || e.col < 0 || e.col >= sz || !std::isfinite(e.value))
          return where + ": coefficient entry out of range or non-finite";
    nvars = std::max(nvars, blk.F.size());
  }
  return "";
}

// Z_k >= 0: exactly zero, or proven positive definite (Z holds exact doubles: no entry
// error). A semidefinite but singular Z_k is not provable this way; the dual generator must
// hand over a definite one (mu S^-1 at a central point is). Empty when every Z_k is.
std::string dual_psd_failure(const Lmi& lmi, const std::vector<MatrixXd>& Z) {
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const MatrixXd& Zk = Z[k];
    const std::string where = "block " + std::to_string(k) + " (" + lmi.blocks[k].name + ")";
    if (Zk != Zk.transpose()) return where + ": Z is not exactly symmetric";
    if (!Zk.isZero(0.0)) {
      const DefinitenessProof p = prove_positive_definite(Zk, MatrixXd::Zero(Zk.rows(), Zk.cols()));
      if (!p.proven) return where + ": Z not proven positive semidefinite: " + p.detail;
    }
  }
  return "";
}

// c0 = sum_k <Z_k, F_k0> - sum_k <|Z_k|, F0_error[k]>, rounded down; and the trace of the
// relaxed blocks' Z_k, rounded up (into out.relaxed_trace_upper).
double objective_lower_bound(const Lmi& lmi, const std::vector<MatrixXd>& Z, const std::vector<MatrixXd>& F0_error,
                             DualProof& out) {
  double c0 = 0.0;
  double trace = 0.0;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const MatrixXd& F0 = lmi.blocks[k].F0;
    for (Index j = 0; j < F0.cols(); ++j)
      for (Index i = 0; i < F0.rows(); ++i) {
        c0 = add_down(c0, mul_down(Z[k](i, j), F0(i, j)));
        if (!F0_error.empty()) c0 = add_down(c0, -mul_up(std::fabs(Z[k](i, j)), F0_error[k](i, j)));
      }
    if (lmi.blocks[k].relaxed)
      for (Index i = 0; i < F0.rows(); ++i) trace = add_up(trace, Z[k](i, i));
  }
  out.relaxed_trace_upper = trace;
  return c0;
}

// r_i = sum_k <Z_k, F_ki> enclosed in [lo, hi]; |r_i| <= max(|lo|, |hi|) (+ the coefficient
// slack). Both norms of r are bounded: |r|_2 for the radius (the claim is about |x|_2, and
// Cauchy-Schwarz is the tight bound there), |r|_1 for the report.
void residual_upper_bounds(const Lmi& lmi, const std::vector<MatrixXd>& Z, double coefficient_rtol, std::size_t nvars,
                           DualProof& out) {
  double residual = 0.0;
  double residual_squares = 0.0;
  for (std::size_t i = 0; i < nvars; ++i) {
    double lo = 0.0, hi = 0.0, slack = 0.0;
    for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
      const AffineBlock& blk = lmi.blocks[k];
      if (i >= blk.F.size()) continue;
      for (const SymEntry& e : blk.F[i]) {
        const double z = Z[k](e.row, e.col);
        lo = add_down(lo, mul_down(z, e.value));
        hi = add_up(hi, mul_up(z, e.value));
        if (coefficient_rtol > 0.0) slack = add_up(slack, mul_up(std::fabs(z), std::fabs(e.value)));
      }
    }
    const double r_i = add_up(std::max(std::fabs(lo), std::fabs(hi)), mul_up(coefficient_rtol, slack));
    residual = add_up(residual, r_i);
    residual_squares = add_up(residual_squares, mul_up(r_i, r_i));
  }
  out.residual_l1_upper = residual;
  out.residual_l2_upper = sqrt_up(residual_squares);
}

}  // namespace

DualProof prove_infeasible(const Lmi& lmi, const std::vector<MatrixXd>& Z,
                           const std::vector<MatrixXd>& F0_error, double coefficient_rtol) {
  DualProof out;
  std::size_t nvars = 0;
  out.detail = dual_shape_error(lmi, Z, F0_error, coefficient_rtol, nvars);
  if (!out.detail.empty()) return out;
  const std::string psd_failure = dual_psd_failure(lmi, Z);
  const double c0 = objective_lower_bound(lmi, Z, F0_error, out);
  residual_upper_bounds(lmi, Z, coefficient_rtol, nvars, out);
  const double residual_l2 = out.residual_l2_upper;
  out.objective_lower = c0;
  if (!psd_failure.empty()) {
    out.detail = psd_failure;
    return out;
  }
  if (!(c0 > 0.0)) {
    out.detail = "sum_k <Z_k, F_k0> >= " + detail::sci6(c0) + " is not proven positive";
    return out;
  }
  if (!std::isfinite(residual_l2)) {
    out.detail = "residual bound is not finite";
    return out;
  }
  // F_k(x) < 0 for every k and Z_k >= 0, not all zero, give sum_k <Z_k, F_k(x)> < 0, i.e.
  // c0 + r.x < 0, so |x|_2 |r|_2 >= -r.x > c0.
  out.radius = residual_l2 == 0.0 ? kInf : div_down(c0, residual_l2);
  out.proven = true;
  out.detail = "no x with |x|_2 <= " + detail::sci6(out.radius) +
               " makes every block negative definite (sum <Z,F0> >= " + detail::sci6(c0) +
               ", |r|_2 <= " + detail::sci6(residual_l2) + ")";
  return out;
}

}  // namespace helisynth
