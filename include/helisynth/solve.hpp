#pragma once
// Log-det barrier path-following for the LMI system of lmi.hpp. Each centring step is
// minimised by a Newton engine chosen at build time (HELISYNTH_NEWTON_ENGINE; Ipopt today).
//
// Feasibility (feasp): minimise t  s.t.  F_k(x) <= t I (relaxed blocks), F_j(x) <= 0 (hard
// eps bounds), |x|_2 <= R. Centring step for barrier weight mu minimises
//     t/mu - sum_k log det(t I - F_k(x)) - sum_j log det(-F_j(x)) - log(R^2 - |x|^2),
// whose central point has duality gap m*mu, m = total_size() + 1.
// Max-decay: maximise gamma with every relaxed block <= -margin I.
// Analytic centre: the centre of { F_k(x) <= -margin I } within the radius.
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "helisynth/lmi.hpp"

namespace helisynth {

enum class SolveStatus {
  Feasible,    // a point with every block negative definite was found (and the objective solved)
  Infeasible,  // dual lower bound on t* is positive: no strictly feasible point in the radius
  Inaccurate,  // stalled, iteration limit, or |t*| inside the duality gap
};
const char* to_string(SolveStatus);

/// Why a solve ended as it did; for Inaccurate, which of the three ways it stayed undecided.
enum class SolveReason {
  Decided,           // Feasible or Infeasible, with the objective solved when one was asked
  IterationLimit,    // the centring-step limit or the Newton engine's iteration limit was reached
  GapTooWide,        // the path converged but |t*| is within the duality gap of 0
  NumericalFailure,  // a centring step left the domain, stalled, or the Newton engine failed
};
/// "decided", "iteration-limit", "gap-too-wide", "numerical-failure".
const char* to_string(SolveReason);

/// The linear solver of the Newton engine's steps. The centring Hessian is dense: Dense factors
/// it with LAPACK (Cholesky, Bunch-Kaufman LDL^T for the inertia when that fails); Mumps is the
/// engine's sparse solver, kept as a second opinion. Results agree within the duality gap, the
/// verdict does not depend on the choice.
enum class LinearSolver { Dense, Mumps };
/// "dense", "mumps".
const char* to_string(LinearSolver);

/// The Newton engine's settings (the engine minimises each centring objective).
struct NewtonEngineSettings {
  int max_iterations = 200;     // Newton iterations per centring step
  double tol = 1e-10;           // gradient norm of the centring objective that ends the last centring
  bool verbose = false;         // the engine's own log on stderr
  LinearSolver linear_solver = LinearSolver::Dense;
};

/// Every setting with its default, in one place; validate() states the ranges.
struct SolverSettings {
  double gap_tol = 1e-8;        // stop when m*mu <= gap_tol * max(1, |objective|)
  double mu_init = 1.0;         // first barrier weight
  double mu_factor = 0.1;       // mu <- mu_factor * mu after each centring step (docs/PERFORMANCE.md)
  int max_outer = 80;           // centring steps
  // Solve LMI (31) for n channels through its n = 1 reduction (the LMI is invariant under
  // V -> Q^T V Q, see reduce.hpp) and lift primal and dual to n; only applies to an Lmi that
  // is exactly build_lmi(lmi.params) with n >= 2. false: solve the full system.
  bool reduce = true;
  NewtonEngineSettings newton;
};

/// Throws InputError naming the field (e.g. "mu_factor") when a setting is outside its range:
/// gap_tol, mu_init, newton.tol finite and > 0; mu_factor in (0, 1) (0 never moves along the
/// path, 1 never shortens mu); max_outer, newton.max_iterations >= 1. solve_lmi calls it first.
void validate(const SolverSettings& settings);

struct DualBlock {
  std::string name;
  Eigen::MatrixXd Z;  // Z_k = mu (t I - F_k(x))^-1 (relaxed) or mu (-F_k(x))^-1 (hard)
};

struct SolveInfo {
  int outer_iterations = 0;
  int newton_iterations = 0;
  double mu = 0.0;
  double gap = 0.0;               // m * mu at the last centring step
  double newton_decrement = 0.0;  // at the returned point
  double seconds = 0.0;
  std::string engine;             // the Newton engine, e.g. "Ipopt 3.x.y, dense LDL^T"
  std::string message;            // why it stopped
  SolveReason reason = SolveReason::NumericalFailure;
  bool reduced = false;           // solved as the n = 1 reduction and lifted
  bool warm_started = false;      // phase 1 followed the path from a WarmStart (not rejected
                                  // up front, nor abandoned for the cold start on failure)
};

struct SolveResult {
  SolveStatus status = SolveStatus::Inaccurate;
  Objective objective = Objective::Feasibility;
  double t = 0.0;        // feasp's t at the returned point (upper bound on t*)
  double t_lower = 0.0;  // dual lower bound on t* (t - gap)
  Eigen::VectorXd x;     // decision vector (indices of lmi.variables)
  std::vector<double> lambda_max;  // largest eigenvalue of each block at x
  std::vector<DualBlock> dual;     // for infeasible results
  double gamma = 0.0;
  SolveInfo info;
};

/// Solves `lmi` for `objective` (Feasibility first; MaxDecay and AnalyticCenter then start
/// from its point). Never throws for solver outcomes.
SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings = {});

/// A start for a sequence of nearby problems (a sweep): a neighbour's solution x (layout of
/// the Lmi being solved) and the barrier weight mu at which phase 1 resumes the path, larger
/// than the neighbour's last mu so that the first centring absorbs the change of data. t
/// starts at lambda_max(x) + sqrt(m) mu (at a centre, t - lambda_max lies between mu and m mu).
/// Rejected, and the cold start used, when x has the wrong size, mu is not positive, or x
/// violates a hard eps bound or the radius; abandoned for the cold start when the path from
/// it fails. The verdict does not depend on the start.
struct WarmStart {
  Eigen::VectorXd x;
  double mu = 1e-3;
};
SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings, const WarmStart& start);

}  // namespace helisynth
