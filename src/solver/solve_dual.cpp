// The dual certificate of an infeasible LMI: Z_k at a centre, its projection, and the radius
// the proof reaches.
#include "solver/path.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>
#include <Eigen/Eigenvalues>
#include "solver/barrier.hpp"
#include "solver/dense_solve.hpp"
#include "solver/newton_engine.hpp"
#include "helisynth/json.hpp"
#include "formats/format.hpp"
#include "solver/primal_dual.hpp"
#include "solver/recession.hpp"
#include "solver/reduce.hpp"

namespace helisynth::detail {

// Dual point Z_k = mu S_k^-1 of a centre.
std::vector<DualBlock> dual_at(const Lmi& lmi, BarrierFunction& f, const Eigen::VectorXd& z) {
  std::vector<DualBlock> out;
  if (!f.evaluate(z.data())) return out;
  const std::vector<Eigen::MatrixXd> W = f.inverses();
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const Eigen::MatrixXd Z = (f.mu() * f.block_weight(k)) * W[k];
    out.push_back({lmi.blocks[k].name, 0.5 * (Z + Z.transpose())});
  }
  return out;
}

// c0 = sum_k <Z_k, F_k0> and residuals r_i = sum_k <Z_k, F_ki> in plain floating point.
std::pair<double, Eigen::VectorXd> dual_values(const Lmi& lmi, const std::vector<DualBlock>& Z) {
  double c0 = 0.0;
  Eigen::VectorXd r = Eigen::VectorXd::Zero(lmi.variables.count);
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    c0 += Z[k].Z.cwiseProduct(b.F0).sum();
    for (std::size_t i = 0; i < b.F.size(); ++i)
      for (const auto& e : b.F[i]) r[static_cast<Eigen::Index>(i)] += Z[k].Z(e.row, e.col) * e.value;
  }
  return {c0, r};
}

// The radius a dual point would certify (MODEL.md section 7), estimated; 0 if c0 <= 0.
double radius_estimate(const Lmi& lmi, const std::vector<DualBlock>& Z) {
  if (Z.size() != lmi.blocks.size()) return 0.0;
  const auto [c0, r] = dual_values(lmi, Z);
  if (!(c0 > 0.0)) return 0.0;
  return c0 / std::max(r.norm(), std::numeric_limits<double>::min());  // the 2-norm the proof uses
}

// Least-norm correction onto { Z : sum_k <Z_k, F_ki> = 0 for all i }: Z_k -= sum_i l_i F_ki
// with G l = r, G_ij = sum_k <F_ki, F_kj>. Kept only if every corrected Z_k stays positive
// definite (checked by Cholesky; the verifier proves it rigorously).
std::vector<DualBlock> project_dual(const Lmi& lmi, const std::vector<DualBlock>& Z) {
  const int nv = lmi.variables.count;
  const auto [c0, r] = dual_values(lmi, Z);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nv, nv);
  for (const auto& b : lmi.blocks) {
    std::map<std::pair<int, int>, std::vector<std::pair<int, double>>> at;
    for (std::size_t i = 0; i < b.F.size(); ++i)
      for (const auto& e : b.F[i]) at[{e.row, e.col}].push_back({static_cast<int>(i), e.value});
    for (const auto& [pos, list] : at)
      for (const auto& [i, vi] : list)
        for (const auto& [j, vj] : list) G(i, j) += vi * vj;
  }
  const Eigen::VectorXd l = G.ldlt().solve(r);
  if (!l.allFinite()) return Z;
  std::vector<DualBlock> out = Z;
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    for (std::size_t i = 0; i < b.F.size(); ++i)
      for (const auto& e : b.F[i]) out[k].Z(e.row, e.col) -= l[static_cast<Eigen::Index>(i)] * e.value;
    Eigen::LLT<Eigen::MatrixXd> llt(out[k].Z);
    if (llt.info() != Eigen::Success) return Z;
  }
  return out;
}

// A checkable infeasibility certificate. The last centre has the best dual objective, but
// S_k is then ill-conditioned (condition ~ 1/mu) and its residuals sit at the gradient's
// rounding floor, which caps the radius c0 / sum |r_i|. So also centre tightly at the mu
// whose gap is half of t*, where S_k is well conditioned and c0 ~ t*/2 > 0, project that Z
// onto the equality constraints, and keep whichever candidate certifies the larger radius.
// `extra` are further candidates (the primal-dual method's Z_k), kept or projected likewise.
std::vector<DualBlock> infeasibility_dual(detail::NewtonEngine& engine, const Lmi& lmi, const PathOutcome& p1,
                                          const SolverSettings& s, const std::vector<std::vector<DualBlock>>& extra) {
  BarrierFunction last(lmi, BarrierMode::Feasibility, p1.mu, 0.0, lmi.params.radius);
  std::vector<DualBlock> best = dual_at(lmi, last, p1.z);
  double best_radius = radius_estimate(lmi, best);
  for (const auto& e : extra) {
    for (const auto& candidate : {e, project_dual(lmi, e)}) {
      const double radius = radius_estimate(lmi, candidate);
      if (radius > best_radius) {
        best_radius = radius;
        best = candidate;
      }
    }
  }
  // Re-centre tightly from the path's own (loose) centre at the largest mu with gap <= t*/2:
  // it is already near that centre, so this takes a Newton step or two.
  const double t = p1.z[p1.z.size() - 1];
  double mu = p1.mu;
  Eigen::VectorXd z = p1.z;
  for (const auto& [mu_c, z_c] : p1.centres) {
    if (last.barrier_degree() * mu_c <= 0.5 * t && mu_c > mu) {
      mu = mu_c;
      z = z_c;
    }
  }
  BarrierFunction f(lmi, BarrierMode::Feasibility, mu, 0.0, lmi.params.radius);
  detail::NewtonLimits ns;
  ns.max_iterations = s.newton.max_iterations;
  ns.tol = s.newton.tol;
  ns.acceptable_tol = 1e3 * ns.tol;
  ns.acceptable_iter = 2;
  const detail::NewtonOutcome r = engine.minimise(f, z, ns);
  for (const auto& candidate : {dual_at(lmi, f, r.z), project_dual(lmi, dual_at(lmi, f, r.z)), project_dual(lmi, best)}) {
    const double radius = radius_estimate(lmi, candidate);
    if (radius > best_radius) {
      best_radius = radius;
      best = candidate;
    }
  }
  return best;
}

// When no point of the hard bounds' box lies strictly inside the radius (its point m nearest
// the origin has |m|_w >= R), the dual that proves it: on the block F0 + c x_j bounding each
// variable with m_j != 0, Z = |m_j| / (|c_j| |m|_2), 0 elsewhere. Then F0 = |c_j| |m_j|, so
// c0 = sum_j |m_j|^2 / |m|_2 = |m|_2 and the residual is r_j = +-|m_j| / |m|_2, |r|_2 = 1: no x
// with |x|_2 < |m|_2 is feasible, the tight radius (Cauchy-Schwarz). Empty when the box
// meets the ball.
std::vector<std::pair<int, double>> empty_domain_witness(const Lmi& lmi) {
  const BoundBox box = bound_box(lmi);
  if (!(box.q >= 1.0)) return {};
  const double norm = box.nearest.norm();
  std::vector<std::pair<int, double>> dual;
  for (Eigen::Index j = 0; j < box.nearest.size(); ++j) {
    const double m = box.nearest[j];
    if (m == 0.0) continue;
    const int k = m > 0.0 ? box.lo_block[static_cast<std::size_t>(j)] : box.hi_block[static_cast<std::size_t>(j)];
    const double c = lmi.blocks[static_cast<std::size_t>(k)].F[static_cast<std::size_t>(j)][0].value;
    dual.emplace_back(k, std::fabs(m) / std::fabs(c) / norm);
  }
  return dual;
}

// "Infeasible" is a claim about the ball |x|_2 <= R, and the dual is its proof: a dual that
// certifies a smaller ball (residuals at the rounding floor of a large n, or R near the
// largest double) decides nothing about R, so the solve is inaccurate and says which radius
// it does reach. The margin keeps a claim the verifier's rigorous bound (a little below this
// estimate) could miss from ever being made.
constexpr double kDualRadiusMargin = 1e-6;

// The radius the verifier can prove from a dual, estimated: c0 / (|r|_2 + e), where e bounds
// the rounding of r as the verifier counts it (each r_i a sum of products, off by up to about
// (terms + 2) u sum |Z F| with the coefficients' own rounding). A computed residual that is
// exactly 0 then still gives a finite radius, as it does in the verifier.
double provable_radius(const Lmi& lmi, const std::vector<DualBlock>& Z) {
  if (Z.size() != lmi.blocks.size()) return 0.0;
  const auto [c0, r] = dual_values(lmi, Z);
  if (!(c0 > 0.0)) return 0.0;
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(r.size());
  Eigen::VectorXd terms = Eigen::VectorXd::Zero(r.size());
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    for (std::size_t i = 0; i < b.F.size(); ++i) {
      const auto at = static_cast<Eigen::Index>(i);
      for (const auto& e : b.F[i]) mass[at] += std::fabs(Z[k].Z(e.row, e.col) * e.value);
      terms[at] += static_cast<double>(b.F[i].size());
    }
  }
  constexpr double u = 0.5 * std::numeric_limits<double>::epsilon();
  const double rounding = ((terms.array() + 2.0) * u * mass.array()).matrix().norm();
  return c0 / std::max(r.norm() + rounding, std::numeric_limits<double>::min());
}

// The verifier proves Z_k >= 0 by a Cholesky factorisation of Z_k - cI with c just below
// lambda_min(Z_k), and its rounding term gamma_{m+1} ||R||_F^2 is about gamma_{m+1} tr Z_k
// (proof/rigorous.cpp). A dual block on the boundary of the cone (the primal-dual method's Z_k of
// an active vertex block near the frontier: lambda_min ~ 1e-16 tr Z_k) is therefore not provable
// as it is, though it is a valid dual point. Such a block gets Z_k + tau I with
// lambda_min + tau = 4 gamma_{m+1} tr Z_k; c0 and every residual move by tau tr F_k0, tau tr F_ki,
// and the radius is estimated again from the lifted point. Blocks already inside are unchanged.
void lift_into_cone(std::vector<DualBlock>& Z) {
  constexpr double u = 0.5 * std::numeric_limits<double>::epsilon();
  for (DualBlock& b : Z) {
    const auto m = static_cast<double>(b.Z.rows());
    const double trace = b.Z.trace();
    if (b.Z.rows() == 0 || !(trace > 0.0) || !b.Z.allFinite()) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b.Z, Eigen::EigenvaluesOnly);
    if (eig.info() != Eigen::Success) continue;
    const double gamma = (m + 1.0) * u / (1.0 - (m + 1.0) * u);
    const double wanted = 4.0 * gamma * trace;
    const double lambda_min = eig.eigenvalues()(0);
    if (lambda_min >= wanted) continue;
    b.Z.diagonal().array() += wanted - lambda_min;
  }
}

void require_dual_reaches_radius(const Lmi& lmi, SolveResult& res) {
  lift_into_cone(res.dual);
  const double R = lmi.params.radius;
  const double reach = provable_radius(lmi, res.dual);
  if (reach / R >= 1.0 + kDualRadiusMargin) return;
  res.status = SolveStatus::Inaccurate;
  res.info.reason = SolveReason::NumericalFailure;
  res.info.message = "t* > 0 on the path, but its dual proves infeasibility only within |x|_2 <= " +
                     detail::sci3(reach) + " (estimated), short of lmi.radius " + detail::sci3(R) +
                     ": undecided";
  res.dual.clear();
}

}  // namespace helisynth::detail
