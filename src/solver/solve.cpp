// Path-following on the log-det barrier (solve.hpp). Each centring step is handed to the
// Newton engine; this file owns the barrier-weight schedule, the stopping rule, the
// feasibility decision, and the way into and out of the n = 1 reduction (reduce.hpp) and the
// scaled variables of a tiny radius.
#include "helisynth/solve.hpp"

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
#include "helisynth/error.hpp"
#include "solver/path.hpp"
#include "solver/dense_solve.hpp"
#include "solver/newton_engine.hpp"
#include "helisynth/json.hpp"
#include "formats/format.hpp"
#include "solver/primal_dual.hpp"
#include "solver/recession.hpp"
#include "solver/reduce.hpp"

namespace helisynth {

const char* to_string(SolveStatus s) { return enum_name(s); }

const char* to_string(SolveReason r) { return enum_name(r); }

const char* to_string(LinearSolver s) { return enum_name(s); }

namespace {

using detail::block_lambda_max;
using detail::bound_box;
using detail::newton_decrement;
using detail::follow_path;
using detail::warm_point;
using detail::cold_start;
using detail::infeasibility_dual;
using detail::empty_domain_witness;
using detail::require_dual_reaches_radius;
using detail::PathOutcome;
using detail::BarrierFunction;
using detail::BarrierMode;
using detail::BoundBox;

// Phase 1 by the primal-dual method (primal_dual.hpp: the polytopic rate bound's 64 vertex
// blocks, where the barrier path crawls), as a path outcome; `duals` gets its
// dual candidates (primal_dual.hpp's early ones and the last).
PathOutcome primal_dual_path(const Lmi& lmi, const SolverSettings& s, std::vector<std::vector<DualBlock>>& duals) {
  detail::PrimalDualSettings ps;
  ps.gap_tol = s.gap_tol;
  // t 100 above lambda_max: a start deeper inside every relaxed block, measured on
  // polytopic-0.5.json: 23 iterations instead of 28 (1: 28, 10: 26, 1000: 22).
  const detail::PrimalDualOutcome r = detail::primal_dual_feasibility(lmi, cold_start(lmi, 100.0), ps);
  PathOutcome out;
  out.z = r.z;
  out.mu = r.mu;
  out.gap = r.gap;
  out.outer = out.newton = r.iterations;
  out.ok = r.ok;
  out.failure = r.iterations >= ps.max_iterations ? SolveReason::IterationLimit : SolveReason::NumericalFailure;
  out.message = r.message;
  out.centres = r.path;
  duals.clear();
  std::vector<std::vector<Eigen::MatrixXd>> all = r.early_duals;
  all.push_back(r.Z);
  for (const auto& Z : all) {
    if (Z.size() != lmi.blocks.size()) continue;
    duals.emplace_back();
    for (std::size_t k = 0; k < Z.size(); ++k) duals.back().push_back({lmi.blocks[k].name, Z[k]});
  }
  return out;
}

// The solve proper, on whatever system it is given (full, or a weighted reduction).
SolveResult solve_system(const Lmi& lmi, Objective objective, const SolverSettings& settings,
                         const WarmStart* warm = nullptr) {
  SolveResult res;
  res.objective = objective;
  res.info.engine = detail::newton_engine_name(settings.newton);
  const bool primal_dual = lmi.params.rate_bound == RateBound::Polytopic;

  // Phase 1, feasp: minimise t over (x, t).
  Eigen::VectorXd z0 = warm && !primal_dual ? warm_point(lmi, *warm) : Eigen::VectorXd();
  res.info.warm_started = z0.size() > 0;
  const double mu_start = res.info.warm_started ? warm->mu : 0.0;
  if (!res.info.warm_started && !primal_dual) z0 = cold_start(lmi);

  detail::NewtonEngine engine(settings.newton);
  std::vector<std::vector<DualBlock>> pd_duals;
  PathOutcome p1 = primal_dual ? primal_dual_path(lmi, settings, pd_duals)
                               : follow_path(engine, lmi, BarrierMode::Feasibility, 0.0, z0, settings, mu_start);
  if (primal_dual) res.info.engine = detail::kPrimalDualEngineName;
  if (res.info.warm_started && !p1.ok) {
    // A start too far from the new centre at that mu: the cold start decides (and the
    // iterations of both count).
    const int spent = p1.newton;
    const int outer = p1.outer;
    p1 = follow_path(engine, lmi, BarrierMode::Feasibility, 0.0, cold_start(lmi), settings);
    p1.newton += spent;
    p1.outer += outer;
    res.info.warm_started = false;
  }
  const int nx = lmi.variables.count;
  res.x = p1.z.head(nx);
  res.t = p1.z[nx];
  // t - m mu bounds t* only at a centre: when the path stopped off it (a centring that did not
  // converge), there is no dual bound, and the lowest double says so.
  res.t_lower = p1.ok ? res.t - p1.gap : std::numeric_limits<double>::lowest();
  res.info.outer_iterations = p1.outer;
  res.info.newton_iterations = p1.newton;
  res.info.mu = p1.mu;
  res.info.gap = p1.gap;
  res.info.newton_decrement = p1.decrement;
  res.info.message = p1.message;

  if (res.t < 0.0) {
    res.status = SolveStatus::Feasible;
    res.info.reason = SolveReason::Decided;
  } else if (res.t_lower > 0.0 && p1.ok) {
    res.status = SolveStatus::Infeasible;
    res.info.reason = SolveReason::Decided;
    res.dual = infeasibility_dual(engine, lmi, p1, settings, pd_duals);
  } else {
    res.status = SolveStatus::Inaccurate;
    res.info.reason = p1.ok ? SolveReason::GapTooWide : p1.failure;
    if (p1.ok) res.info.message = "t* is within the duality gap of 0: feasibility undecided";
  }

  // Phase 2, from the strictly feasible point, when asked and the margin is reachable.
  const double margin = lmi.params.margin;
  if (res.status == SolveStatus::Feasible && objective != Objective::Feasibility) {
    if (res.t < -margin) {
      const BarrierMode mode = objective == Objective::MaxDecay ? BarrierMode::MaxDecay : BarrierMode::Centre;
      SolverSettings s2 = settings;
      if (mode == BarrierMode::Centre) s2.mu_init = 1.0;
      PathOutcome p2 = follow_path(engine, lmi, mode, margin, res.x, s2);
      res.info.outer_iterations += p2.outer;
      res.info.newton_iterations += p2.newton;
      res.info.mu = p2.mu;
      res.info.gap = mode == BarrierMode::Centre ? 0.0 : p2.gap;
      res.info.newton_decrement = p2.decrement;
      res.info.message = p2.message;
      if (p2.ok) {
        res.x = p2.z;
      } else {
        res.status = SolveStatus::Inaccurate;
        res.info.reason = p2.failure;
      }
    } else {
      res.info.message = "margin " + detail::sci3(margin) + " exceeds the feasibility margin -t* = " +
                         detail::sci3(-res.t) + "; returned the feasp point";
    }
  }
  return res;
}

// The same system in u = x / s: F_ki -> s F_ki, radius R / s. The barrier keeps its radius
// term as x / R, which covers R up to the largest double, but its Hessian holds R^-2, which
// overflows for R below about 1e-154; in u the radius is 1 and nothing over- or underflows.
// A dual point is the same matrices Z_k in both variables (c0 and positivity do not depend on
// the scaling; residuals scale by s, and the verifier recomputes them from the original data).
Lmi scale_variables(const Lmi& lmi, double s) {
  Lmi out = lmi;
  out.params.radius = lmi.params.radius / s;
  for (auto& b : out.blocks)
    for (auto& F : b.F)
      for (auto& e : F) e.value *= s;
  return out;
}
}  // namespace

namespace {

// Reduction (when it applies), variable scaling (tiny radius), solve, and the way back.
SolveResult solve_lmi_from(const Lmi& lmi, Objective objective, const SolverSettings& settings,
                           const WarmStart* warm) {
  const auto start = std::chrono::steady_clock::now();
  SolveResult res;
  if (const auto witness = empty_domain_witness(lmi); !witness.empty()) {
    // No point of the radius ball meets the hard bounds, so feasp's program is empty
    // (t* = +inf, reported as the largest double); the witness's dual proves it for
    // |x|_2 < |m|_2 (for free eps, m = their lower bounds), which the verifier accepts when
    // that reaches R.
    res.objective = objective;
    res.status = SolveStatus::Infeasible;
    res.t = res.t_lower = std::numeric_limits<double>::max();
    res.x = Eigen::VectorXd::Zero(lmi.variables.count);
    for (std::size_t j = 0; j < lmi.blocks.size(); ++j)
      res.dual.push_back({lmi.blocks[j].name, Eigen::MatrixXd::Zero(lmi.blocks[j].size, lmi.blocks[j].size)});
    for (const auto& [k, z] : witness) res.dual[static_cast<std::size_t>(k)].Z(0, 0) = z;
    res.info.engine = detail::newton_engine_name(settings.newton);
    res.info.reason = SolveReason::Decided;
    res.info.message = "the hard bounds (free eps) cannot hold inside |x|_2 <= radius " + detail::sci3(lmi.params.radius) +
                       ": feasp's program has no point";
  } else {
    const bool reduce = settings.reduce && detail::is_reducible(lmi);
    const Lmi reduced = reduce ? detail::reduce_lmi(lmi) : Lmi{};
    const Lmi& system = reduce ? reduced : lmi;
    const double s = std::min(1.0, lmi.params.radius);
    // The warm start in the variables of the system actually solved.
    WarmStart w;
    if (warm) {
      w = *warm;
      if (reduce && w.x.size() == lmi.variables.count) w.x = detail::reduce_point(lmi, reduced, w.x);
      w.x /= s;
    }
    const WarmStart* wp = warm ? &w : nullptr;
    res = s < 1.0 ? solve_system(scale_variables(system, s), objective, settings, wp)
                  : solve_system(system, objective, settings, wp);
    res.x *= s;
    if (reduce) {
      res.x = detail::lift_primal(lmi, reduced, res.x);
      res.dual = detail::lift_dual(lmi, reduced, res.dual);
      res.info.reduced = true;
      res.info.message += " (n = 1 symmetry reduction, lifted to n = " + std::to_string(lmi.variables.n) + ")";
    }
  }
  // On the full system and the original variables, as the verifier sees the dual.
  if (res.status == SolveStatus::Infeasible) require_dual_reaches_radius(lmi, res);
  res.gamma = res.x[lmi.variables.gamma];
  res.lambda_max = block_lambda_max(lmi, res.x);
  res.info.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return res;
}

// Phase 2 of a polytopic LMI runs the primal barrier path of the other forms, which crawls on
// the 64 vertex blocks (the valley primal_dual.hpp describes): max-decay stops at Ipopt's
// iteration limit on problems/polytopic-0.5.json (273 Newton iterations, then "inaccurate"), so
// it is refused before any work. analytic-center converges there (52 Newton iterations).
void require_supported(const Lmi& lmi, Objective objective) {
  if (lmi.params.rate_bound == RateBound::Polytopic && objective == Objective::MaxDecay) {
    throw InputError("/lmi/objective",
                     "max-decay is not available with lmi.rate_bound \"polytopic\" (its phase 2 does not converge on "
                     "the 64 vertex blocks); use feasibility or analytic-center");
  }
}

}  // namespace

SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings) {
  validate(settings);
  require_supported(lmi, objective);
  return solve_lmi_from(lmi, objective, settings, nullptr);
}

SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings, const WarmStart& start) {
  validate(settings);
  require_supported(lmi, objective);
  return solve_lmi_from(lmi, objective, settings, &start);
}

}  // namespace helisynth
