// The central path of the log-det barrier method: start points, centring steps with retreats,
// the predictor, warm starts.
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


double lambda_max_of(const Eigen::MatrixXd& A) {
  if (A.rows() == 1) return A(0, 0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, Eigen::EigenvaluesOnly);
  return es.eigenvalues().maxCoeff();
}

std::vector<double> block_lambda_max(const Lmi& lmi, const Eigen::VectorXd& x) {
  std::vector<double> out;
  for (const auto& b : lmi.blocks) out.push_back(lambda_max_of(b.evaluate(x)));
  return out;
}

Eigen::VectorXd norm_weights(const Lmi& lmi) {
  const Eigen::Index nx = lmi.variables.count;
  if (lmi.norm_weight.empty()) return Eigen::VectorXd::Ones(nx);
  return Eigen::Map<const Eigen::VectorXd>(lmi.norm_weight.data(), nx);
}

BoundBox bound_box(const Lmi& lmi) {
  const Eigen::Index nx = lmi.variables.count;
  BoundBox box;
  box.lo = Eigen::VectorXd::Constant(nx, -std::numeric_limits<double>::infinity());
  box.hi = Eigen::VectorXd::Constant(nx, std::numeric_limits<double>::infinity());
  box.lo_block.assign(static_cast<std::size_t>(nx), -1);
  box.hi_block.assign(static_cast<std::size_t>(nx), -1);
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k) {
    const AffineBlock& b = lmi.blocks[k];
    if (b.relaxed || b.size != 1) continue;
    int var = -1;
    for (std::size_t j = 0; j < b.F.size(); ++j) {
      if (b.F[j].empty()) continue;
      var = var == -1 && b.F[j].size() == 1 ? static_cast<int>(j) : -2;
    }
    if (var < 0) continue;
    const double c = b.F[static_cast<std::size_t>(var)][0].value;
    const double bound = -b.F0(0, 0) / c;
    if (c < 0.0 && bound > box.lo[var]) {
      box.lo[var] = bound;
      box.lo_block[static_cast<std::size_t>(var)] = static_cast<int>(k);
    }
    if (c > 0.0 && bound < box.hi[var]) {
      box.hi[var] = bound;
      box.hi_block[static_cast<std::size_t>(var)] = static_cast<int>(k);
    }
  }
  box.nearest = Eigen::VectorXd::Zero(nx);
  for (Eigen::Index j = 0; j < nx; ++j) box.nearest[j] = std::min(std::max(0.0, box.lo[j]), box.hi[j]);
  box.q = (norm_weights(lmi).cwiseSqrt().cwiseProduct(box.nearest) / lmi.params.radius).norm();
  return box;
}

// A start point strictly inside every hard bound and the radius: P1 = (eps5 + 1) I,
// P3 = (eps6 + 1) I, the rest 0, gamma = 1, free eps at the geometric mean of its bounds.
Eigen::VectorXd initial_point(const Lmi& lmi) {
  Decision d;
  const int n = lmi.variables.n;
  for (std::size_t i = 0; i < static_cast<std::size_t>(kMaxEpsilon); ++i) {
    const EpsilonSpec& e = lmi.params.epsilon[i];
    d.epsilon[i] = e.free ? std::sqrt(e.min * e.max) : e.value;
  }
  d.P1 = (d.epsilon[4] + 1.0) * Eigen::MatrixXd::Identity(n, n);
  d.P3 = (d.epsilon[5] + 1.0) * Eigen::MatrixXd::Identity(n, n);
  d.P2 = d.X = d.Y = Eigen::MatrixXd::Zero(n, n);
  d.gamma = 1.0;
  Eigen::VectorXd x = pack(lmi, d);
  // Pull the point inside the radius if the problem's radius is tiny (in the norm of the
  // radius constraint, weighted for a reduced system).
  const double R = lmi.params.radius;
  const Eigen::VectorXd w = norm_weights(lmi);
  const double norm = (w.cwiseSqrt().cwiseProduct(x) / R).norm();  // |x|_w / R without forming R^2
  if (norm < 0.5) return x;
  x *= 0.5 / norm;
  // Pulling in can push a free eps below its lower bound. Then start from the point of the
  // bound box nearest the origin (every other variable 0), moved into the box's interior and
  // kept inside the radius.
  const BoundBox box = bound_box(lmi);
  const Eigen::VectorXd& lo = box.lo;
  const Eigen::VectorXd& hi = box.hi;
  if (((x.array() > lo.array()) && (x.array() < hi.array())).all()) return x;
  const Eigen::VectorXd& m = box.nearest;
  const double q = box.q;
  if (!(q < 1.0)) return x;  // no box point inside the radius (empty_domain_witness's case)
  // Scale m out by c = (1 + 1/q) / 2 > 1 (halfway to the radius), capped at the box's
  // midpoint; a bound at exactly 0 gets a step into the box of a fraction of the free room.
  const double c = q > 0.0 ? 0.5 * (1.0 + 1.0 / q) : 1.0;
  const double room = 0.25 * (1.0 - q) * R / std::sqrt(static_cast<double>(x.size()));
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double mid = 0.5 * (lo[j] + hi[j]);  // infinite or NaN for a one-sided box
    double v = m[j] * c;
    if (m[j] == 0.0 && lo[j] == 0.0) v = room / std::sqrt(w[j]);
    if (m[j] == 0.0 && hi[j] == 0.0) v = -room / std::sqrt(w[j]);
    if (v > 0.0 && std::isfinite(mid)) v = std::min(v, mid);  // stays below hi
    if (v < 0.0 && std::isfinite(mid)) v = std::max(v, mid);  // stays above lo
    x[j] = v;
  }
  return x;
}

// Newton decrement lambda^2 = g^T H^-1 g of the textbook objective phi/mu at z.
double newton_decrement(BarrierFunction& f, const Eigen::VectorXd& z) {
  if (!f.evaluate(z.data())) return std::numeric_limits<double>::infinity();
  const Eigen::VectorXd& g = f.gradient();
  const Eigen::MatrixXd& H = f.hessian();
  const auto Hg = detail::spd_solve(H, g);  // H > 0 inside the domain
  if (!Hg) return std::numeric_limits<double>::infinity();
  const double l2 = g.dot(*Hg) / f.mu();
  return std::sqrt(std::max(0.0, l2));
}

// Newton iterations a loose centring may take before the path retreats (see follow_path),
// and how often it may retreat: each retreat takes the square root of the mu step.
constexpr int kLooseNewtonCap = 30;
constexpr int kMaxRetreats = 6;

// Tangent predictor along the central path. At a centre, c + mu grad B = 0; differentiating
// in mu gives dz/dmu = (mu hess B)^-1 c / mu, so moving mu -> sigma mu predicts
// dz = -(1 - sigma) H^-1 c with H the Hessian of phi. The step is halved until it stays
// inside the domain (at most a few times; the corrector does the rest).
Eigen::VectorXd predict(BarrierFunction& centred, const Eigen::VectorXd& z, const Eigen::VectorXd& c,
                        double sigma, BarrierFunction& next) {
  if (!centred.evaluate(z.data())) return z;
  const auto Hc = detail::spd_solve(centred.hessian(), c);  // H > 0
  if (!Hc || !Hc->allFinite()) return z;
  const Eigen::VectorXd d = -(1.0 - sigma) * *Hc;
  double step = 1.0;
  for (int k = 0; k < 8; ++k, step *= 0.5) {
    const Eigen::VectorXd trial = z + step * d;
    if (next.evaluate(trial.data())) return trial;
  }
  return z;
}

// The first barrier weight: the mu for which z0 is closest to the central path, i.e. the
// minimiser over s = 1/mu of the Newton decrement^2 of c^T z s + B(z) at z0,
// s^2 c'H^-1 c + 2 s c'H^-1 g + g'H^-1 g with g, H the barrier's gradient and Hessian:
// s* = -c'H^-1 g / c'H^-1 c. Falls back to `fallback` when that is not positive.
double most_central_mu(const Lmi& lmi, BarrierMode mode, double margin, const Eigen::VectorXd& z0,
                       double fallback) {
  BarrierFunction b(lmi, mode, 1.0, margin, lmi.params.radius);
  if (!b.evaluate(z0.data())) return fallback;
  const Eigen::VectorXd& c = b.linear_objective();
  const Eigen::VectorXd g = b.gradient() - c;  // barrier part only (mu = 1)
  const auto Hc = detail::spd_solve(b.hessian(), c);
  if (!Hc) return fallback;
  const double s = -Hc->dot(g) / Hc->dot(c);
  return std::isfinite(s) && s > 0.0 ? std::min(1.0 / s, 1e6) : fallback;
}

// The stopping rules of the loose (intermediate) and tight (last) centrings of a path.
std::pair<NewtonLimits, NewtonLimits> centring_limits(const SolverSettings& s, BarrierMode mode) {
  detail::NewtonLimits loose;
  loose.max_iterations = s.newton.max_iterations;
  loose.tol = std::max(s.newton.tol, 1e-3);
  detail::NewtonLimits tight = loose;
  tight.tol = s.newton.tol;
  // The engine's 'acceptable' stop (measured on the bundled and reference problems: about 20% fewer
  // Newton iterations than without it): a loose step ends after four iterates with gradient below 1; the
  // last centre after two below 1e-5, because at small mu the gradient's rounding floor
  // (S_k has condition ~1/mu) sits near 1e-6, far above the 1e-10 target. That is accurate
  // enough for t (an upper bound at a strictly feasible point) and the gap; the dual point of
  // an infeasible problem is re-centred separately where S_k is well conditioned.
  loose.acceptable_tol = 1e3 * loose.tol;
  loose.acceptable_iter = 4;
  tight.acceptable_tol = std::max(1e-5, 1e3 * tight.tol);
  tight.acceptable_iter = 2;
  // A long step in mu can leave the iterate many Dikin-ellipsoid radii from the new centre
  // (e.g. when a free eps must travel to its far bound), where Newton crawls about one radius
  // per iteration. A loose centring is therefore capped, and when it fails the path retreats
  // to the last centre with a shorter step sigma <- sqrt(sigma).
  loose.max_iterations = std::min(s.newton.max_iterations, kLooseNewtonCap);
  // The last centring of a path starts at the predictor's point, a few Newton steps from its
  // centre. When the engine's gradient test has not passed after kLooseNewtonCap iterations it is
  // at the rounding floor: near the feasibility boundary the objective's rounding noise
  // stalls the engine's line search with a gradient of ~1e-5 (steps of ~1e-9 cut to 2e-3 of their
  // length, 200 iterations until its limit). The Newton decrement, measured after the call,
  // then decides as it does for a loose step. An analytic centre (Centre) is one centring
  // from wherever phase 1 ended, so it keeps the full budget.
  if (mode != BarrierMode::Centre) tight.max_iterations = std::min(s.newton.max_iterations, kLooseNewtonCap);
  return {loose, tight};
}

// Follows the central path of `mode` from z0 until barrier_degree * mu <= gap_tol * scale.
// Intermediate centres are loose (a Newton decrement well below 1 is all path-following
// needs); the last one is polished to newton.tol, because the gap bound and the dual point
// are only as good as its centring.
// mu_start > 0 resumes the path at that weight (a warm start) instead of the most central one.
// A warm path (mu_start > 0, from another problem's point) gives up at its first stall
// instead of retreating: the caller then solves cold, which costs less than the retreats.
PathOutcome follow_path(detail::NewtonEngine& engine, const Lmi& lmi, BarrierMode mode, double margin,
                        Eigen::VectorXd z0, const SolverSettings& s, double mu_start) {
  PathOutcome out;
  const auto [loose, tight] = centring_limits(s, mode);
  double mu = s.mu_init;
  if (mu_start > 0.0) {
    mu = mu_start;
  } else if (mode != BarrierMode::Centre) {
    mu = most_central_mu(lmi, mode, margin, z0, s.mu_init);
  }
  out.z = std::move(z0);
  double sigma = s.mu_factor;
  Eigen::VectorXd centre;
  double centre_mu = 0.0;
  int retreats = 0;
  for (int k = 0; k < s.max_outer; ++k) {
    BarrierFunction f(lmi, mode, mu, margin, lmi.params.radius);
    const double scale_now =
        mode == BarrierMode::Feasibility ? std::max(1.0, std::abs(out.z[out.z.size() - 1]))
        : mode == BarrierMode::MaxDecay  ? std::max(1.0, std::abs(out.z[lmi.variables.gamma]))
                                         : 1.0;
    const bool last = mode == BarrierMode::Centre || f.barrier_degree() * mu <= s.gap_tol * scale_now;
    detail::NewtonOutcome r = engine.minimise(f, out.z, last ? tight : loose);
    out.newton += r.iterations;
    out.outer = k + 1;
    out.mu = mu;
    out.gap = f.barrier_degree() * mu;
    const bool inside = f.evaluate(r.z.data());
    // The decrement costs a Hessian and a factorisation: measure it where it decides
    // something (the last centre, or a centring that the engine did not call converged).
    if (inside && (last || !r.converged())) out.decrement = newton_decrement(f, r.z);
    const bool stalled = !inside || (!r.converged() && out.decrement > 0.5);
    if (stalled && mu_start > 0.0) {
      out.ok = false;
      out.failure = SolveReason::NumericalFailure;
      out.message = "warm path stalled: " + r.message;
      return out;
    }
    if (stalled && centre.size() > 0 && retreats < kMaxRetreats && mode != BarrierMode::Centre) {
      sigma = std::sqrt(sigma);
      mu = centre_mu * sigma;
      out.z = centre;
      ++retreats;
      continue;
    }
    if (!inside) {
      out.ok = false;
      out.failure = SolveReason::NumericalFailure;
      out.message = "centring left the domain: " + r.message;
      return out;
    }
    out.z = r.z;
    out.centres.emplace_back(mu, out.z);
    if (!r.converged() && out.decrement > 0.5) {
      out.ok = false;
      out.failure = r.stop == detail::NewtonStop::IterationLimit ? SolveReason::IterationLimit : SolveReason::NumericalFailure;
      out.message = "centring did not converge: " + r.message;
      return out;
    }
    if (last) {
      out.message = mode == BarrierMode::Centre ? "analytic centre, Newton decrement " + detail::sci3(out.decrement)
                                                : "duality gap " + detail::sci3(out.gap) + " reached";
      return out;
    }
    centre = out.z;
    centre_mu = mu;
    // After a success, lengthen the step again (back towards mu_factor).
    sigma = std::max(s.mu_factor, sigma * sigma);
    BarrierFunction next(lmi, mode, mu * sigma, margin, lmi.params.radius);
    out.z = predict(f, out.z, f.linear_objective(), sigma, next);
    mu *= sigma;
  }
  out.ok = false;
  out.failure = SolveReason::IterationLimit;
  out.message = "centring-step limit reached before the duality gap";
  return out;
}

// z = (x, t) with t = lambda_max of the relaxed blocks at x + shift.
Eigen::VectorXd lift_t(const Lmi& lmi, const Eigen::VectorXd& x, double shift) {
  Eigen::VectorXd z(x.size() + 1);
  z.head(x.size()) = x;
  double lmax = -std::numeric_limits<double>::infinity();
  const std::vector<double> l = block_lambda_max(lmi, x);
  for (std::size_t k = 0; k < lmi.blocks.size(); ++k)
    if (lmi.blocks[k].relaxed) lmax = std::max(lmax, l[k]);
  z[x.size()] = lmax + shift;
  return z;
}

// The phase-1 start of a warm start (x in this system's variables), or empty when it is not
// strictly inside the hard bounds and the radius.
Eigen::VectorXd warm_point(const Lmi& lmi, const WarmStart& w) {
  if (w.x.size() != lmi.variables.count || !w.x.allFinite() || !(w.mu > 0.0)) return {};
  BarrierFunction probe(lmi, BarrierMode::Feasibility, w.mu, 0.0, lmi.params.radius);
  const Eigen::VectorXd z = lift_t(lmi, w.x, std::sqrt(probe.barrier_degree()) * w.mu);
  if (!probe.evaluate(z.data())) return {};
  return z;
}

// The cold phase-1 start: initial_point lifted to t = lambda_max + 1, with every recession
// coordinate (recession.hpp; none for the norm rate bound) moved to the barrier's minimum
// along it, where each centre of the path has it.
Eigen::VectorXd cold_start(const Lmi& lmi, double t_shift) {
  Eigen::VectorXd z = lift_t(lmi, initial_point(lmi), t_shift);
  const auto coords = detail::recession_coordinates(lmi);
  if (!coords.empty()) detail::place_recession_coordinates(lmi, coords, z);
  return z;
}

}  // namespace helisynth::detail
