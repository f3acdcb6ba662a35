// Primal-dual interior-point phase 1 with Nesterov-Todd scaling (primal_dual.hpp).
#include "solver/primal_dual.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "formats/format.hpp"
#include "solver/barrier.hpp"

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

// S_k(z) = t I - F_k(x) (relaxed) or -F_k(x) (hard), with their Cholesky factors; false when
// one is not positive definite.
bool slacks(const Lmi& lmi, const VectorXd& z, std::vector<MatrixXd>& S, std::vector<Llt>& L) {
  const int nx = lmi.variables.count;
  const VectorXd x = z.head(nx);
  S.resize(lmi.blocks.size());
  L.resize(lmi.blocks.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    b.evaluate_into(x, S[k]);
    S[k] = -S[k];
    if (b.relaxed) S[k].diagonal().array() += z[nx];
    L[k].compute(S[k]);
    if (L[k].info() != Eigen::Success) return false;
  }
  return true;
}

// dS_k = -A_k^T dz: -(F_k(dx) - F_k0) + dt I on relaxed blocks.
MatrixXd slack_step(const AffineBlock& b, const VectorXd& dz, int nx) {
  MatrixXd d = b.F0 - b.evaluate(dz.head(nx));
  if (b.relaxed) d.diagonal().array() += dz[nx];
  return d;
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

// The largest alpha with A + alpha dA > 0 (A = L L^T): 1 / -lambda_min(L^-1 dA L^-T), or +inf.
double max_step(const Llt& L, const MatrixXd& dA) {
  const MatrixXd T = L.matrixL().solve(dA);
  MatrixXd C = L.matrixL().solve(T.transpose());
  C = (0.5 * (C + C.transpose())).eval();
  const double lmin = negative_lambda_min(C);
  return lmin < 0.0 ? -1.0 / lmin : std::numeric_limits<double>::infinity();
}

// The Nesterov-Todd scaling W = G G^T (W S W = Z) from S = L L^T: with L^T Z L = Q diag(l) Q^T,
// G = L^-T Q diag(l)^1/4, so that G^T S G = G^-1 Z G^-T = V = diag(l)^1/2.
struct NtScaling {
  MatrixXd G, Ginv, W;
  VectorXd v;
};

NtScaling nt_scaling(const Llt& L, const MatrixXd& Z) {
  const MatrixXd Lm = L.matrixL();
  MatrixXd M = Lm.transpose() * Z * Lm;
  M = (0.5 * (M + M.transpose())).eval();
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(M);
  const VectorXd l = es.eigenvalues().cwiseMax(std::numeric_limits<double>::min());
  NtScaling nt;
  nt.v = l.cwiseSqrt();
  const VectorXd q = nt.v.cwiseSqrt();  // l^1/4
  nt.G = L.matrixU().solve(es.eigenvectors()) * q.asDiagonal();
  nt.Ginv = q.cwiseInverse().asDiagonal() * es.eigenvectors().transpose() * Lm.transpose();
  nt.W = nt.G * nt.G.transpose();
  return nt;
}

struct Direction {
  VectorXd dz;
  std::vector<MatrixXd> dS, dZ;
};

// H dz = -c - sigma mu A(S^-1) + A(R); dS = -A^T dz; dZ = sigma mu S^-1 - Z - R - W dS W, with
// R = 0 (predictor) or Mehrotra's second-order term (corrector).
Direction direction(const Lmi& lmi, const Llt& H, const VectorXd& rhs, double sigma_mu, const std::vector<MatrixXd>& Sinv,
                    const std::vector<MatrixXd>& Z, const std::vector<NtScaling>& nt, const std::vector<MatrixXd>* R) {
  Direction d;
  d.dz = H.solve(rhs);
  const int nx = lmi.variables.count;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    d.dS.push_back(slack_step(lmi.blocks[k], d.dz, nx));
    MatrixXd dZ = sigma_mu * Sinv[k] - Z[k] - nt[k].W * d.dS[k] * nt[k].W;
    if (R) dZ -= (*R)[k];
    d.dZ.push_back(0.5 * (dZ + dZ.transpose()));
  }
  return d;
}

// Mehrotra's term G L_V^-1(sym(dZ^ dS^)) G^T, dZ^ = G^-1 dZ G^-T, dS^ = G^T dS G, with
// L_V(X) = (V X + X V) / 2 inverted entrywise (V diagonal).
std::vector<MatrixXd> second_order(const std::vector<NtScaling>& nt, const Direction& a) {
  std::vector<MatrixXd> R;
  for (std::size_t k = 0; k < nt.size(); ++k) {
    const MatrixXd dZ = nt[k].Ginv * a.dZ[k] * nt[k].Ginv.transpose();
    const MatrixXd dS = nt[k].G.transpose() * a.dS[k] * nt[k].G;
    MatrixXd Y = 0.5 * (dZ * dS + dS * dZ.transpose());
    const VectorXd& v = nt[k].v;
    for (Eigen::Index j = 0; j < Y.cols(); ++j)
      for (Eigen::Index i = 0; i < Y.rows(); ++i) Y(i, j) *= 2.0 / (v[i] + v[j]);
    R.push_back(nt[k].G * Y * nt[k].G.transpose());
  }
  return R;
}

struct Steps {
  double primal = std::numeric_limits<double>::infinity();  // z, S
  double dual = std::numeric_limits<double>::infinity();    // Z
};

Steps max_steps(const std::vector<Llt>& LS, const std::vector<Llt>& LZ, const Direction& d) {
  Steps s;
  for (std::size_t k = 0; k < LS.size(); ++k) {
    s.primal = std::min(s.primal, max_step(LS[k], d.dS[k]));
    s.dual = std::min(s.dual, max_step(LZ[k], d.dZ[k]));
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
  std::vector<Llt> LS, LZ(K);
  VectorXd z = z0;
  if (!slacks(lmi, z, S, LS) || !f.evaluate(z.data())) {
    out.message = "primal-dual start is not strictly feasible";
    return out;
  }
  // Z = mu0 S^-1 with mu0 the least-squares fit of the dual equations c + mu0 A(S^-1) = 0.
  const VectorXd g0 = f.gradient() - c;
  const double mu0 = std::clamp(-c.dot(g0) / g0.squaredNorm(), 1e-6, 1e6);
  for (std::size_t k = 0; k < K; ++k) Z[k] = mu0 * LS[k].solve(MatrixXd::Identity(S[k].rows(), S[k].cols()));
  for (int it = 0; it <= s.max_iterations; ++it) {
    if (!f.evaluate(z.data())) {
      out.message = "primal-dual iterate left the domain";
      break;
    }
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
    for (std::size_t k = 0; k < K; ++k) {
      Sinv[k] = LS[k].solve(MatrixXd::Identity(S[k].rows(), S[k].cols()));
      nt[k] = nt_scaling(LS[k], Z[k]);
      W[k] = nt[k].W;
      LZ[k].compute(Z[k]);
      if (LZ[k].info() != Eigen::Success) out.message = "dual matrix lost definiteness";
    }
    if (!out.message.empty()) break;
    f.set_inverses(W);
    const Llt H(f.hessian());
    if (H.info() != Eigen::Success) {
      out.message = "primal-dual Schur matrix not positive definite";
      break;
    }
    // Mehrotra's centring: sigma = (mu_aff / mu)^3 from the affine-scaling step.
    const Direction affine = direction(lmi, H, -c, 0.0, Sinv, Z, nt, nullptr);
    const Steps sa = max_steps(LS, LZ, affine);
    const double ap = std::min(1.0, sa.primal), ad = std::min(1.0, sa.dual);
    const double mu_aff = inner(Z, S, &affine, ad, ap) / degree;
    const double sigma = std::clamp(std::pow(std::max(mu_aff, 0.0) / out.mu, 3.0), 0.0, 1.0);
    const std::vector<MatrixXd> R = second_order(nt, affine);
    f.set_inverses(R);
    const VectorXd AR = f.gradient() - c;  // A(R)
    const Direction d = direction(lmi, H, -c - sigma * out.mu * g + AR, sigma * out.mu, Sinv, Z, nt, &R);
    const Steps st = max_steps(LS, LZ, d);
    double alpha_p = std::min(1.0, s.step_fraction * st.primal);
    const double alpha_d = std::min(1.0, s.step_fraction * st.dual);
    VectorXd trial = z + alpha_p * d.dz;
    while (!slacks(lmi, trial, S, LS) && alpha_p > 1e-12) {  // rounding at the boundary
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
