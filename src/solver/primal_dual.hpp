#pragma once
// Internal: feasp's phase 1 (minimise t over z = (x, t) with every S_k(z) = t I - F_k(x) > 0,
// hard blocks unrelaxed, |x|_w <= R) by a primal-dual interior-point method, for the LMIs
// where the primal barrier path of solve.cpp crawls.
//
// Why: the polytopic rate bound (MODEL.md 4c) has 64 vertex blocks of 8n, barrier degree
// ~2069. Its feasible set at the scale of t* (eps5, eps6 near their upper bounds, P, X, Y of
// ~1e3) is a long curved valley: Newton on the primal barrier from the generic start moves
// about one Dikin radius (~2.6) per iteration along it and needs ~800 iterations in all. A
// primal-dual method with Nesterov-Todd scaling (the direction of SDPT3 and SeDuMi; CSDP's
// HKM is its sibling) does not follow the primal centres and takes ~30.
//
// The method: variables z, dual matrices Z_k >= 0 (Z_k = mu S_k^-1 on the central path, the
// dual point of the certificate), with sum_k <Z_k, A_ki> = -c_i where S_k = C_k - sum_i z_i A_ki
// (A_ki = F_ki, A_kt = -I on relaxed blocks) and c = e_t. z stays strictly feasible at every
// iterate (S_k = S_k(z) exactly); Z starts at mu0 S_k^-1 and its residual r = c + A(Z) is
// driven to 0 by the steps. The radius is the hard block [[R I, W^1/2 x], [., R]] >= 0.
// Each iteration solves H dz = -c - sigma mu A(S^-1) with H_ij = sum_k tr(W_k A_ki W_k A_kj),
// W_k the NT scaling point (W S W = Z), assembled by BarrierFunction's Hessian code; then
// dS = -A^T dz, dZ = sigma mu S^-1 - Z - W dS W. sigma is Mehrotra's (mu_aff / mu)^3.
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"

namespace helisynth::detail {

/// SolveInfo::engine of a solve whose phase 1 ran here.
inline constexpr const char* kPrimalDualEngineName = "helisynth primal-dual (Nesterov-Todd, Mehrotra)";

struct PrimalDualSettings {
  double gap_tol = 1e-8;      // stop when sum_k <Z_k, S_k> <= gap_tol * max(1, |t|)...
  double residual_tol = 1e-9; // ...and |c + A(Z)|_inf <= residual_tol * max(1, max_k |Z_k|_inf)
  int max_iterations = 100;
  double step_fraction = 0.95; // of the step to the boundary
};

struct PrimalDualOutcome {
  Eigen::VectorXd z;               // (x, t), strictly feasible
  std::vector<Eigen::MatrixXd> Z;  // one per block of the Lmi (the radius block's dropped)
  double gap = 0.0;                // sum_k <Z_k, S_k>, radius block included
  double residual = 0.0;           // |c + A(Z)|_inf at the end
  double mu = 0.0;                 // gap / degree
  int iterations = 0;
  // (mu, z) of every iterate. The primal barrier's central path is this method's (its radius
  // term is the radius block's log det up to a constant), so a barrier centring at mu from z
  // is a few Newton steps (solve.cpp's well-conditioned infeasibility dual starts there).
  std::vector<std::pair<double, Eigen::VectorXd>> path;
  // Z_k (radius block dropped) of the first three iterates with t > 0 and gap <= t / 2.
  std::vector<std::vector<Eigen::MatrixXd>> early_duals;
  bool ok = false;                 // both tolerances met
  std::string message;
};

/// From a strictly feasible phase-1 point z0 (solve.cpp's cold start).
PrimalDualOutcome primal_dual_feasibility(const Lmi& lmi, const Eigen::VectorXd& z0, const PrimalDualSettings& s);

}  // namespace helisynth::detail
