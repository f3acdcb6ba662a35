// Primal-dual interior-point phase 1 with Nesterov-Todd scaling (primal_dual.hpp).
#include "solver/primal_dual.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "formats/format.hpp"
#include "solver/barrier.hpp"
#include "solver/dense_kernels.hpp"

namespace helisynth::detail {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Llt = Eigen::LLT<MatrixXd>;

// The Lmi with feasp's radius as its last, hard block: -[[R I, D^1/2 x], [x^T D^1/2, R]] <= 0,
// D = diag(norm_weight), i.e. |x|_w <= R. Its log det is (count + 1) log R + log(1 - |x|_w^2 / R^2),
// the primal barrier's radius term up to a constant.
Lmi with_radius_block(const Lmi& lmi) {
  Lmi out = lmi;
  const int nx = lmi.variables.count;
  const double R = lmi.params.radius;
  AffineBlock b;
  b.name = "radius";
  b.size = nx + 1;
  b.relaxed = false;
  b.F0 = -R * MatrixXd::Identity(b.size, b.size);
  b.F.resize(static_cast<std::size_t>(nx));
  for (int i = 0; i < nx; ++i) {
    const double w = lmi.norm_weight.empty() ? 1.0 : std::sqrt(lmi.norm_weight[static_cast<std::size_t>(i)]);
    b.F[static_cast<std::size_t>(i)] = canonical_entries({{i, nx, -w}, {nx, i, -w}});
  }
  out.blocks.push_back(std::move(b));
  if (!out.block_weight.empty()) out.block_weight.push_back(1.0);
  return out;
}

// S_k(z) = t I - F_k(x) (relaxed) or -F_k(x) (hard), with their lower Cholesky factors; false
// when one is not positive definite.
bool slacks(const Lmi& lmi, const VectorXd& z, std::vector<MatrixXd>& S, std::vector<MatrixXd>& L) {
  const int nx = lmi.variables.count;
  const VectorXd x = z.head(nx);
  S.resize(lmi.blocks.size());
  L.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    b.evaluate_into(x, S[k]);
    S[k] = -S[k];
    if (b.relaxed) S[k].diagonal().array() += z[nx];
    if (!dense::cholesky(S[k], L[k])) return false;
  }
  return true;
}

// The smallest eigenvalue of a symmetric C when it is negative (else 0): Householder
// tridiagonalisation, then bisection on Sturm counts to a relative 1e-6 of the Gershgorin
// width. A step length needs no more, and it costs a fraction of a full eigensolve.
double negative_lambda_min(const MatrixXd& C) {
  const Eigen::Tridiagonalization<MatrixXd> tri(C);
  const VectorXd d = tri.diagonal();
  const VectorXd e = tri.subDiagonal();
  const Eigen::Index n = d.size();
  const auto below = [&](double x) {  // eigenvalues < x
    int count = 0;
    double q = 1.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double off = i > 0 ? e[i - 1] * e[i - 1] : 0.0;
      q = d[i] - x - (i > 0 ? off / q : 0.0);
      if (q == 0.0) q = -std::numeric_limits<double>::min();
      if (q < 0.0) ++count;
    }
    return count;
  };
  if (below(0.0) == 0) return 0.0;
  double lo = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double r = (i > 0 ? std::fabs(e[i - 1]) : 0.0) + (i + 1 < n ? std::fabs(e[i]) : 0.0);
    lo = std::min(lo, d[i] - r);
  }
  double hi = 0.0;
  const double width = -lo;
  for (int k = 0; k < 200 && hi - lo > 1e-6 * width; ++k) {
    const double mid = 0.5 * (lo + hi);
    if (below(mid) > 0) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  return lo;  // at or below lambda_min: the step it gives is never too long
}

// min(cap, the largest alpha with V + alpha X > 0), V = diag(v) > 0: the step is
// 1 / -lambda_min(C) (+inf when C >= 0), C = V^-1/2 X V^-1/2. A lower bound b on lambda_min (the
// larger of Gershgorin's and -|C|_F, less a margin for its rounding) bounds the step from
// below by 1 / -b; when that is already >= cap the eigenvalue is not needed, and the result is
// the same.
double scaled_step(const VectorXd& v, const MatrixXd& X, double cap) {
  thread_local MatrixXd C;
  const VectorXd r = v.cwiseSqrt().cwiseInverse();
  C = r.asDiagonal() * X * r.asDiagonal();
  dense::symmetrize(C);
  double gershgorin = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < C.cols(); ++i)
    gershgorin = std::min(gershgorin, 2.0 * C(i, i) - C.col(i).lpNorm<1>());
  double bound = std::max(gershgorin, -C.norm());
  bound -= 1e-10 * std::fabs(bound);
  if (bound >= 0.0 || -1.0 / bound >= cap) return cap;
  // The step is >= cap iff I / cap + C >= 0: a Cholesky factorisation (a quarter of the
  // tridiagonalisation's work) settles it for most blocks once the cap is the least step so far.
  thread_local MatrixXd M, L;
  M = C;
  M.diagonal().array() += 1.0 / cap;
  if (dense::cholesky(M, L)) return cap;
  const double lmin = negative_lambda_min(C);
  return lmin < 0.0 ? std::min(cap, -1.0 / lmin) : cap;
}

// The Nesterov-Todd scaling W = G G^T (W S W = Z) from S = L L^T: with L^T Z L = Q diag(l) Q^T,
// G = L^-T Q diag(l)^1/4, so that G^T S G = G^-1 Z G^-T = V = diag(l)^1/2.
struct NtScaling {
  MatrixXd G, Ginv, W;
  VectorXd v;
};

// False when Z is not positive definite (or the eigensolver fails).
bool nt_scaling(const MatrixXd& L, const MatrixXd& Z, NtScaling& nt) {
  thread_local MatrixXd M, Q;
  thread_local VectorXd l;
  M = Z;
  dense::trmm(false, false, L, M);  // Z L
  dense::trmm(true, true, L, M);    // L^T Z L
  dense::symmetrize(M);
  // Eigen's solver: on 32 x 32 faster here than LAPACK's dsyevd or dsyevr (measured).
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
  if (es.info() != Eigen::Success || !(es.eigenvalues()[0] > 0.0)) return false;  // Z > 0 iff L^T Z L > 0
  l = es.eigenvalues();
  Q = es.eigenvectors();
  l = l.cwiseMax(std::numeric_limits<double>::min());
  nt.v = l.cwiseSqrt();
  const VectorXd q = nt.v.cwiseSqrt();  // l^1/4
  nt.G = Q;
  dense::trsm(true, true, L, nt.G);  // L^-T Q
  nt.G = nt.G * q.asDiagonal();
  M = Q;
  dense::trmm(true, false, L, M);  // L Q
  nt.Ginv = (M * q.cwiseInverse().asDiagonal()).transpose();
  dense::gemm(false, true, 1.0, nt.G, nt.G, 0.0, nt.W);
  dense::symmetrize(nt.W);
  return true;
}

// out = op(X) A op'(X), op and op' the identity or the transpose (tx, ty): two products.
void congruence(const MatrixXd& X, bool tx, const MatrixXd& A, bool ty, MatrixXd& out) {
  thread_local MatrixXd T;
  dense::gemm(tx, false, 1.0, X, A, 0.0, T);
  dense::gemm(false, ty, 1.0, T, X, 0.0, out);
}

struct Direction {
  VectorXd dz;
  std::vector<MatrixXd> dS, dZ;
};

// H dz = -c - sigma mu A(S^-1) + A(R); dS = -A^T dz; dZ = sigma mu S^-1 - Z - R - W dS W, with
// R = 0 (predictor) or Mehrotra's second-order term (corrector). Into d (its buffers reused).
void direction(const Lmi& lmi, const Llt& H, const VectorXd& rhs, double sigma_mu, const std::vector<MatrixXd>& Sinv,
               const std::vector<MatrixXd>& Z, const std::vector<NtScaling>& nt, const std::vector<MatrixXd>* R,
               Direction& d) {
  thread_local MatrixXd WdSW;
  d.dz = H.solve(rhs);
  const int nx = lmi.variables.count;
  const VectorXd dx = d.dz.head(nx);
  d.dS.resize(lmi.blocks.size());
  d.dZ.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    MatrixXd& dS = d.dS[k];
    b.evaluate_into(dx, dS);
    dS = b.F0 - dS;  // -(F_k(dx) - F_k0)
    if (b.relaxed) dS.diagonal().array() += d.dz[nx];
    congruence(nt[k].W, false, dS, false, WdSW);
    MatrixXd& dZ = d.dZ[k];
    dZ = sigma_mu * Sinv[k] - Z[k] - WdSW;
    if (R) dZ -= (*R)[k];
    dense::symmetrize(dZ);
  }
}

// A direction in the scaled space of the NT scaling, where S and Z are both V:
// dS^ = G^T dS G, dZ^ = G^-1 dZ G^-T.
struct Scaled {
  std::vector<MatrixXd> dS, dZ;
};

void scale(const std::vector<NtScaling>& nt, const Direction& d, Scaled& h) {
  h.dS.resize(nt.size());
  h.dZ.resize(nt.size());
  for (std::size_t k = 0; k < nt.size(); ++k) {
    congruence(nt[k].G, true, d.dS[k], false, h.dS[k]);
    congruence(nt[k].Ginv, false, d.dZ[k], true, h.dZ[k]);
  }
}

// Mehrotra's term G L_V^-1(sym(dZ^ dS^)) G^T of the affine direction's scaled h, with
// L_V(X) = (V X + X V) / 2 inverted entrywise (V diagonal). Into R.
void second_order(const std::vector<NtScaling>& nt, const Scaled& h, std::vector<MatrixXd>& R) {
  thread_local MatrixXd P, Y;
  R.resize(nt.size());
  for (std::size_t k = 0; k < nt.size(); ++k) {
    dense::gemm(false, false, 1.0, h.dZ[k], h.dS[k], 0.0, P);
    Y = 0.5 * (P + P.transpose());  // dS^ dZ^ = (dZ^ dS^)^T: both symmetric
    const VectorXd& v = nt[k].v;
    for (Eigen::Index j = 0; j < Y.cols(); ++j)
      for (Eigen::Index i = 0; i < Y.rows(); ++i) Y(i, j) *= 2.0 / (v[i] + v[j]);
    congruence(nt[k].G, false, Y, true, R[k]);
  }
}

struct Steps {
  double primal = std::numeric_limits<double>::infinity();  // z, S
  double dual = std::numeric_limits<double>::infinity();    // Z
};

// The step lengths to the boundary, each capped at cap (the caller uses min(cap, step) only):
// S + alpha dS > 0 iff V + alpha dS^ > 0 (and Z likewise), and every block's step is capped at
// the least found so far.
Steps max_steps(const std::vector<NtScaling>& nt, const Scaled& h, double cap) {
  Steps s{cap, cap};
  for (std::size_t k = 0; k < nt.size(); ++k) {
    s.primal = scaled_step(nt[k].v, h.dS[k], s.primal);
    s.dual = scaled_step(nt[k].v, h.dZ[k], s.dual);
  }
  return s;
}

double inner(const std::vector<MatrixXd>& A, const std::vector<MatrixXd>& B, const Direction* d = nullptr,
             double a = 0.0, double b = 0.0) {
  double sum = 0.0;
  for (std::size_t k = 0; k < A.size(); ++k) {
    if (d == nullptr) {
      sum += A[k].cwiseProduct(B[k]).sum();
    } else {
      sum += (A[k] + a * d->dZ[k]).cwiseProduct(B[k] + b * d->dS[k]).sum();
    }
  }
  return sum;
}

// Z = mu0 S^-1 (S^-1 from the Cholesky factors LS) with mu0 the least-squares fit of the dual
// equations c + mu0 A(S^-1) = 0; `gradient` is the barrier's at z, c + A(S^-1).
void start_dual(const VectorXd& gradient, const VectorXd& c, const std::vector<MatrixXd>& LS,
                std::vector<MatrixXd>& Z) {
  const VectorXd g0 = gradient - c;
  const double mu0 = std::clamp(-c.dot(g0) / g0.squaredNorm(), 1e-6, 1e6);
  for (std::size_t k = 0; k < Z.size(); ++k) {
    dense::spd_inverse(LS[k], Z[k]);
    Z[k] *= mu0;
  }
}

}  // namespace

PrimalDualOutcome primal_dual_feasibility(const Lmi& input, const VectorXd& z0, const PrimalDualSettings& s) {
  PrimalDualOutcome out;
  out.z = z0;
  const Lmi lmi = with_radius_block(input);
  const int nx = lmi.variables.count;
  const std::size_t K = lmi.blocks.size();
  double degree = 0.0;
  for (const auto& b : lmi.blocks) degree += b.size;
  BarrierFunction f(lmi, BarrierMode::Feasibility, 1.0, 0.0, std::numeric_limits<double>::infinity());
  const VectorXd& c = f.linear_objective();
  std::vector<MatrixXd> S, Sinv(K), Z(K), W(K);
  std::vector<NtScaling> nt(K);
  std::vector<MatrixXd> LS, R;  // LS: the lower Cholesky factors of S_k
  Direction affine, d;
  Scaled h;
  VectorXd z = z0;
  bool inside = slacks(lmi, z, S, LS);
  if (!inside || !f.evaluate(z.data())) {
    out.message = "primal-dual start is not strictly feasible";
    return out;
  }
  start_dual(f.gradient(), c, LS, Z);
  for (int it = 0; it <= s.max_iterations; ++it) {
    if (!inside) {
      out.message = "primal-dual iterate left the domain";
      break;
    }
    // S^-1 from the factors of the last slacks(); the barrier's own evaluate() would factor
    // every S_k a second time.
    for (std::size_t k = 0; k < K; ++k) dense::spd_inverse(LS[k], Sinv[k]);
    f.set_inverses(Sinv);
    const VectorXd g = f.gradient() - c;  // A(S^-1)
    f.set_inverses(Z);
    const VectorXd r = f.gradient();  // c + A(Z)
    out.gap = inner(Z, S);
    out.mu = out.gap / degree;
    out.residual = r.lpNorm<Eigen::Infinity>();
    out.iterations = it;
    out.path.emplace_back(out.mu, z);
    // Dual candidates of an infeasible problem: the first iterates whose gap is below t/2, where
    // Z is still well conditioned (eigenvalues ~ mu / lambda(S)) and its residual is that of a
    // full step, far below the final iterate's nearly singular Z after projection.
    if (z[nx] > 0.0 && out.gap <= 0.5 * z[nx] && out.early_duals.size() < 3)
      out.early_duals.emplace_back(Z.begin(), Z.end() - 1);
    double zscale = 1.0;
    for (const auto& Zk : Z) zscale = std::max(zscale, Zk.lpNorm<Eigen::Infinity>());
    const double t = z[nx];
    if (out.gap <= s.gap_tol * std::max(1.0, std::abs(t)) && out.residual <= s.residual_tol * zscale) {
      out.ok = true;
      out.message = "duality gap " + sci3(out.gap) + " reached (primal-dual, residual " + sci3(out.residual) + ")";
      break;
    }
    if (it == s.max_iterations) {
      out.message = "primal-dual iteration limit before the duality gap";
      break;
    }
    W.resize(K);
    for (std::size_t k = 0; k < K && out.message.empty(); ++k) {
      if (!nt_scaling(LS[k], Z[k], nt[k])) out.message = "dual matrix lost definiteness";
      W[k] = nt[k].W;  // (W is handed to f by move below)
    }
    if (!out.message.empty()) break;
    f.set_inverses(std::move(W));
    const Llt H(f.hessian());
    if (H.info() != Eigen::Success) {
      out.message = "primal-dual Schur matrix not positive definite";
      break;
    }
    // Mehrotra's centring: sigma = (mu_aff / mu)^3 from the affine-scaling step.
    direction(lmi, H, -c, 0.0, Sinv, Z, nt, nullptr, affine);
    scale(nt, affine, h);
    const Steps sa = max_steps(nt, h, 1.0);
    const double ap = std::min(1.0, sa.primal), ad = std::min(1.0, sa.dual);
    const double mu_aff = inner(Z, S, &affine, ad, ap) / degree;
    const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / out.mu, 3.0), 0.0, 1.0);
    second_order(nt, h, R);
    f.set_inverses(R);
    const VectorXd AR = f.gradient() - c;  // A(R)
    direction(lmi, H, -c - sigma * out.mu * g + AR, sigma * out.mu, Sinv, Z, nt, &R, d);
    scale(nt, d, h);
    // (the cap a little above 1 / step_fraction, so that step_fraction * cap is not rounded below 1)
    const Steps st = max_steps(nt, h, (1.0 + 1e-12) / s.step_fraction);
    double alpha_p = std::min(1.0, s.step_fraction * st.primal);
    const double alpha_d = std::min(1.0, s.step_fraction * st.dual);
    VectorXd trial = z + alpha_p * d.dz;
    while (!(inside = slacks(lmi, trial, S, LS)) && alpha_p > 1e-12) {  // rounding at the boundary
      alpha_p *= 0.5;
      trial = z + alpha_p * d.dz;
    }
    z = trial;
    for (std::size_t k = 0; k < K; ++k) Z[k] += alpha_d * d.dZ[k];
  }
  out.z = z;
  Z.pop_back();  // the radius block's
  out.Z = std::move(Z);
  return out;
}

}  // namespace helisynth::detail
