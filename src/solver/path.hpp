#pragma once
// Internal to the solver: the central path of the barrier method (path.cpp) and the dual
// certificates of an infeasible LMI (solve_dual.cpp), as solve.cpp uses them.
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"
#include "helisynth/solve.hpp"
#include "solver/barrier.hpp"
#include "solver/newton_engine.hpp"

namespace helisynth::detail {

using detail::BarrierFunction;
using detail::BarrierMode;
// The box lo_j <= x_j <= hi_j that the 1 x 1 hard blocks F0 + c x_j <= 0 (a single variable)
// put on the variables, with the block giving each finite bound; and the weighted norm ratio
// of the box's point nearest the origin to the radius.
struct BoundBox {
  Eigen::VectorXd lo, hi;
  std::vector<int> lo_block, hi_block;
  Eigen::VectorXd nearest;  // the box point nearest the origin
  double q = 0.0;           // |nearest|_w / R
};
struct PathOutcome {
  Eigen::VectorXd z;
  double mu = 0.0;
  double gap = 0.0;
  double decrement = 0.0;
  int outer = 0;
  int newton = 0;
  bool ok = true;
  SolveReason failure = SolveReason::Decided;  // when !ok
  std::string message;
  std::vector<std::pair<double, Eigen::VectorXd>> centres;  // (mu, z) of every centring step
};

std::vector<double> block_lambda_max(const Lmi& lmi, const Eigen::VectorXd& x);

BoundBox bound_box(const Lmi& lmi);

// Newton decrement lambda^2 = g^T H^-1 g of the textbook objective phi/mu at z.
double newton_decrement(BarrierFunction& f, const Eigen::VectorXd& z);

// Follows the central path of `mode` from z0 until barrier_degree * mu <= gap_tol * scale.
// Intermediate centres are loose (a Newton decrement well below 1 is all path-following
// needs); the last one is polished to newton.tol, because the gap bound and the dual point
// are only as good as its centring.
// mu_start > 0 resumes the path at that weight (a warm start) instead of the most central one.
// A warm path (mu_start > 0, from another problem's point) gives up at its first stall
// instead of retreating: the caller then solves cold, which costs less than the retreats.
PathOutcome follow_path(detail::NewtonEngine& engine, const Lmi& lmi, BarrierMode mode, double margin,
                        Eigen::VectorXd z0, const SolverSettings& s, double mu_start = 0.0);

// The phase-1 start of a warm start (x in this system's variables), or empty when it is not
// strictly inside the hard bounds and the radius.
Eigen::VectorXd warm_point(const Lmi& lmi, const WarmStart& w);

// The cold phase-1 start: initial_point lifted to t = lambda_max + 1, with every recession
// coordinate (recession.hpp; none for the norm rate bound) moved to the barrier's minimum
// along it, where each centre of the path has it.
Eigen::VectorXd cold_start(const Lmi& lmi, double t_shift = 1.0);

// A checkable infeasibility certificate. The last centre has the best dual objective, but
// S_k is then ill-conditioned (condition ~ 1/mu) and its residuals sit at the gradient's
// rounding floor, which caps the radius c0 / sum |r_i|. So also centre tightly at the mu
// whose gap is half of t*, where S_k is well conditioned and c0 ~ t*/2 > 0, project that Z
// onto the equality constraints, and keep whichever candidate certifies the larger radius.
// `extra` are further candidates (the primal-dual method's Z_k), kept or projected likewise.
std::vector<DualBlock> infeasibility_dual(detail::NewtonEngine& engine, const Lmi& lmi, const PathOutcome& p1,
                                          const SolverSettings& s, const std::vector<std::vector<DualBlock>>& extra = {});

// When no point of the hard bounds' box lies strictly inside the radius (its point m nearest
// the origin has |m|_w >= R), the dual that proves it: on the block F0 + c x_j bounding each
// variable with m_j != 0, Z = |m_j| / (|c_j| |m|_2), 0 elsewhere. Then F0 = |c_j| |m_j|, so
// c0 = sum_j |m_j|^2 / |m|_2 = |m|_2 and the residual is r_j = +-|m_j| / |m|_2, |r|_2 = 1: no x
// with |x|_2 < |m|_2 is feasible, the tight radius (Cauchy-Schwarz). Empty when the box
// meets the ball.
std::vector<std::pair<int, double>> empty_domain_witness(const Lmi& lmi);

/// Moves every dual block whose smallest eigenvalue is below what the verifier's Cholesky proof
/// can resolve (about gamma_{m+1} tr Z_k, proof/rigorous.cpp) inside the cone by a multiple of I.
void lift_into_cone(std::vector<DualBlock>& Z);

/// An infeasible verdict stands only when its dual, lifted into the cone, proves the radius.
void require_dual_reaches_radius(const Lmi& lmi, SolveResult& res);

}  // namespace helisynth::detail
