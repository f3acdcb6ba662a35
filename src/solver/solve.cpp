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

using detail::BarrierFunction;
using detail::BarrierMode;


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

// The box lo_j <= x_j <= hi_j that the 1 x 1 hard blocks F0 + c x_j <= 0 (a single variable)
// put on the variables, with the block giving each finite bound; and the weighted norm ratio
// of the box's point nearest the origin to the radius.
struct BoundBox {
  Eigen::VectorXd lo, hi;
  std::vector<int> lo_block, hi_block;
  Eigen::VectorXd nearest;  // the box point nearest the origin
  double q = 0.0;           // |nearest|_w / R
};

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

// Follows the central path of `mode` from z0 until barrier_degree * mu <= gap_tol * scale.
// Intermediate centres are loose (a Newton decrement well below 1 is all path-following
// needs); the last one is polished to newton.tol, because the gap bound and the dual point
// are only as good as its centring.
// mu_start > 0 resumes the path at that weight (a warm start) instead of the most central one.
// A warm path (mu_start > 0, from another problem's point) gives up at its first stall
// instead of retreating: the caller then solves cold, which costs less than the retreats.
PathOutcome follow_path(detail::NewtonEngine& engine, const Lmi& lmi, BarrierMode mode, double margin,
                        Eigen::VectorXd z0, const SolverSettings& s, double mu_start = 0.0) {
  PathOutcome out;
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
  double mu = s.mu_init;
  if (mu_start > 0.0) {
    mu = mu_start;
  } else if (mode != BarrierMode::Centre) {
    mu = most_central_mu(lmi, mode, margin, z0, s.mu_init);
  }
  out.z = std::move(z0);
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
                                          const SolverSettings& s, const std::vector<std::vector<DualBlock>>& extra = {}) {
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
Eigen::VectorXd cold_start(const Lmi& lmi, double t_shift = 1.0) {
  Eigen::VectorXd z = lift_t(lmi, initial_point(lmi), t_shift);
  const auto coords = detail::recession_coordinates(lmi);
  if (!coords.empty()) detail::place_recession_coordinates(lmi, coords, z);
  return z;
}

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

void require_dual_reaches_radius(const Lmi& lmi, SolveResult& res) {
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

}  // namespace

SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings) {
  validate(settings);
  return solve_lmi_from(lmi, objective, settings, nullptr);
}

SolveResult solve_lmi(const Lmi& lmi, Objective objective, const SolverSettings& settings, const WarmStart& start) {
  validate(settings);
  return solve_lmi_from(lmi, objective, settings, &start);
}

}  // namespace helisynth
