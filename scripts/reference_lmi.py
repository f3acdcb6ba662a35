#!/usr/bin/python3
"""Independent reference solver for LMI (31) of MODEL.md section 4 (cvxopt SDP).

Written from MODEL.md alone, sharing no code with the C++ tool, so that its t* values can be
used as fixtures (tests/data/reference_tstar.json) for the tool's own solver.

Problem (feasp semantics, MODEL.md section 4):
    minimise t  subject to
        M(x)         <= t I   (10n x 10n, the block table of (31))
        -[[P1, P2], [P2^T, P3]] <= t I
        eps5 I - P1  <= t I
        eps6 I - P3  <= t I
        -gamma       <= t
        min_i <= eps_i <= max_i   for each free eps_i (hard, not relaxed by t)
        optional |x|_2 <= R       (x = all decision variables except t; off by default:
                                   the tool's default R = 1e9 is inactive in every case
                                   below, the optimal points have |x| < 1e5)
The system is strictly feasible iff t* < 0.

Block (1,5): "as-printed" = Y^T (MODEL.md, the paper); "corrected" = Y (include/helisynth/
lmi.hpp explains why: eps6 L2^T L2 must be bounded by eps6^-1 Y Y^T).

How each value of tests/data/reference_tstar.json is produced (`reference_lmi.py table`):
  * cvxopt.solvers.sdp (cvxopt version recorded in the file), objective t, the blocks above
    as 's' cones, gamma and the eps bounds as 'l' constraints. Tolerances abstol = reltol =
    feastol = 1e-10 (the first rung of the ladder 1e-10, 1e-9, 1e-8 that reports
    status 'optimal'; the rung used and the status are recorded per case).
  * t_star is cvxopt's primal objective; t_dual is its dual objective (a lower bound up to
    the solver's accuracy); t_point = max_k lambda_max(F_k(x)) over the relaxed blocks at the
    returned x, recomputed here with numpy (so x is feasible for every t >= t_point, hence
    t* <= t_point up to rounding of the eigenvalue computation), and the hard eps bounds
    are checked at x.
  * n = 1 cases with fixed eps are also solved by an independent route (scalar_tstar_reduced:
    Schur complement by hand, analytic elimination of x and gamma, scipy SLSQP for the rest,
    bisection on t), and by the closed-form lower bound of scalar_tstar_lower_bound.

Symmetry (used as a cross-check in the table): every constant block of (31) is a multiple of
I, so (P1, P2, P3, X, Y) -> (Q^T P1 Q, ..., Q^T Y Q) maps M(x) to diag(Q..Q)^T M(x) diag(Q..Q)
for any orthogonal Q, in both layouts. Averaging a feasible point over the signed permutation
matrices (a convex combination, which keeps feasibility, t and even |x|_2 <= R) gives one whose
matrices are multiples of I, i.e. n copies of the n = 1 problem, where Y = Y^T. Hence t* does
not depend on n nor on the layout; only the gains of a non-scalar solution do.

Usage:
    reference_lmi.py solve [--n 4] [--M1 0.2] [--M2 0.3] [--layout corrected|as-printed]
                           [--eps 1,1,1,1,1,1] [--free 3,4,5,6] [--eps-min 0.01]
                           [--eps-max 1000] [--radius R]
    reference_lmi.py table [--out tests/data/reference_tstar.json]
Needs the Debian python (numpy, scipy, cvxopt); the pyenv python3 on PATH lacks them.
"""
import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from typing import List, Optional

import cvxopt
import numpy as np
import scipy
from cvxopt import matrix, solvers
from scipy.optimize import minimize

TOLERANCE_LADDER = (1e-10, 1e-9, 1e-8)


@dataclass
class Spec:
    n: int = 4
    M1: float = 0.2
    M2: float = 0.3
    layout: str = "corrected"  # or "as-printed"
    eps: List[float] = field(default_factory=lambda: [1.0] * 6)  # values of the fixed ones
    free: List[bool] = field(default_factory=lambda: [False] * 6)
    eps_min: List[float] = field(default_factory=lambda: [0.01] * 6)
    eps_max: List[float] = field(default_factory=lambda: [1000.0] * 6)
    radius: Optional[float] = None

    def describe(self):
        eps = {}
        for i in range(6):
            key = "eps%d" % (i + 1)
            if self.free[i]:
                eps[key] = {"free": True, "min": self.eps_min[i], "max": self.eps_max[i]}
            else:
                eps[key] = {"free": False, "value": self.eps[i]}
        return {"n": self.n, "M1": self.M1, "M2": self.M2, "layout": self.layout,
                "epsilon": eps, "radius": self.radius}


# ---- decision variables -------------------------------------------------------------------
# x = [P1 (upper triangle, row by row), P2 (row-major), P3 (upper), X (row-major),
#      Y (row-major), gamma, free eps in order 1..6]; the SDP appends t.

def sym_pairs(n):
    return [(i, j) for i in range(n) for j in range(i, n)]


def variable_count(spec):
    n = spec.n
    return 2 * len(sym_pairs(n)) + 3 * n * n + 1 + sum(spec.free)


@dataclass
class Decision:
    P1: np.ndarray
    P2: np.ndarray
    P3: np.ndarray
    X: np.ndarray
    Y: np.ndarray
    gamma: float
    eps: List[float]


def unpack(spec, x, linear_part=False):
    """Matrices of x. linear_part=True: fixed eps count as 0 (to extract coefficients)."""
    n = spec.n
    k = 0

    def sym():
        nonlocal k
        S = np.zeros((n, n))
        for (i, j) in sym_pairs(n):
            S[i, j] = S[j, i] = x[k]
            k += 1
        return S

    def full():
        nonlocal k
        F = np.array(x[k:k + n * n], dtype=float).reshape(n, n)
        k += n * n
        return F

    P1 = sym()
    P2 = full()
    P3 = sym()
    X = full()
    Y = full()
    gamma = float(x[k])
    k += 1
    eps = []
    for i in range(6):
        if spec.free[i]:
            eps.append(float(x[k]))
            k += 1
        else:
            eps.append(0.0 if linear_part else spec.eps[i])
    return Decision(P1, P2, P3, X, Y, gamma, eps)


# ---- the blocks, from the table of MODEL.md section 4 -------------------------------------

def assemble_M(d, spec, constant=True):
    """M(x) of (31). constant=False drops the constant I blocks (2,9), (2,10)."""
    n = spec.n
    I = np.eye(n)
    e1, e2, e3, e4, e5, e6 = d.eps
    Pi11 = -(d.X + d.X.T) + (e3 + e4) * spec.M1 * I + d.gamma * I
    Pi22 = (d.P2 + d.P2.T) + (e3 + e4) * spec.M2 * I + d.gamma * I
    B15 = d.Y.T if spec.layout == "as-printed" else d.Y
    one = 1.0 if constant else 0.0
    upper = {
        (0, 0): Pi11, (0, 1): d.P1 - d.Y, (0, 2): d.X.T, (0, 3): d.P2, (0, 4): B15,
        (0, 5): d.P2,
        (1, 1): Pi22, (1, 6): d.P2.T, (1, 7): d.P3, (1, 8): one * I, (1, 9): one * I,
        (2, 2): -e5 * I, (3, 3): -e6 * I, (4, 4): -e6 * I, (5, 5): -e3 * I, (6, 6): -e5 * I,
        (7, 7): -e4 * I, (8, 8): -e1 * I, (9, 9): -e2 * I,
    }
    M = np.zeros((10 * n, 10 * n))
    for (r, c), blk in upper.items():
        M[r * n:(r + 1) * n, c * n:(c + 1) * n] = blk
        if r != c:
            M[c * n:(c + 1) * n, r * n:(r + 1) * n] = blk.T
    return M


def side_blocks(d, spec):
    """The side conditions of Theorem 1 / eq. (30) in '<= 0' form."""
    n = spec.n
    I = np.eye(n)
    P = np.block([[d.P1, d.P2], [d.P2.T, d.P3]])
    return {
        "P": -P,
        "P1-eps5": d.eps[4] * I - d.P1,
        "P3-eps6": d.eps[5] * I - d.P3,
    }


def relaxed_blocks(d, spec, constant=True):
    blocks = {"M": assemble_M(d, spec, constant)}
    blocks.update(side_blocks(d, spec))  # linear in d: no constant of their own
    return blocks


def affine_form(spec):
    """F_k(x) = F_k0 + sum_i x_i F_ki for every relaxed block (exact: coefficients 0, +-1,
    M1, M2; each F_ki is the linear part evaluated at a unit vector)."""
    nv = variable_count(spec)
    zero = np.zeros(nv)
    F0 = relaxed_blocks(unpack(spec, zero), spec, constant=True)
    Fi = []
    for v in range(nv):
        e = np.zeros(nv)
        e[v] = 1.0
        Fi.append(relaxed_blocks(unpack(spec, e, linear_part=True), spec, constant=False))
    return F0, Fi


# ---- the SDP ------------------------------------------------------------------------------

def solve(spec, ladder=TOLERANCE_LADDER):
    nv = variable_count(spec)
    F0, Fi = affine_form(spec)
    names = list(F0.keys())
    # cvxopt: minimise c^T z s.t. hs - Gs z >= 0 (PSD), hl - Gl z >= 0; z = [x, t].
    # F(x) - t I <= 0  <=>  -F0 - sum x_i F_i + t I >= 0.
    Gs, hs = [], []
    for name in names:
        m = F0[name].shape[0]
        G = np.zeros((m * m, nv + 1))
        for v in range(nv):
            G[:, v] = Fi[v][name].flatten(order="F")
        G[:, nv] = -np.eye(m).flatten(order="F")
        Gs.append(matrix(G))
        hs.append(matrix(-F0[name]))
    gamma_index = 2 * len(sym_pairs(spec.n)) + 3 * spec.n * spec.n
    rows, rhs = [], []
    row = np.zeros(nv + 1)
    row[gamma_index] = -1.0
    row[nv] = -1.0
    rows.append(row)  # -gamma - t <= 0
    rhs.append(0.0)
    k = gamma_index + 1
    for i in range(6):
        if spec.free[i]:
            lo = np.zeros(nv + 1)
            lo[k] = -1.0
            rows.append(lo)  # -eps_i <= -min_i
            rhs.append(-spec.eps_min[i])
            hi = np.zeros(nv + 1)
            hi[k] = 1.0
            rows.append(hi)  # eps_i <= max_i
            rhs.append(spec.eps_max[i])
            k += 1
    if spec.radius is not None:
        # |x|_2 <= R as the LMI [[R, x^T], [x, R I]] >= 0 (Schur: R^2 - |x|^2 >= 0).
        m = nv + 1
        G = np.zeros((m * m, nv + 1))
        for v in range(nv):
            E = np.zeros((m, m))
            E[0, v + 1] = E[v + 1, 0] = -1.0
            G[:, v] = E.flatten(order="F")
        Gs.append(matrix(G))
        hs.append(matrix(spec.radius * np.eye(m)))
    Gl = matrix(np.array(rows))
    hl = matrix(np.array(rhs))
    c = matrix(np.r_[np.zeros(nv), 1.0])

    attempts = []
    sol, used = None, None
    for tol in ladder:
        opts = {"abstol": tol, "reltol": tol, "feastol": tol, "maxiters": 500,
                "show_progress": False}
        try:
            s = solvers.sdp(c, Gl=Gl, hl=hl, Gs=Gs, hs=hs, options=opts)
        except ArithmeticError as e:  # cvxopt's scaling update can divide by zero when the
            # requested accuracy is beyond reach; the next, looser rung is tried
            attempts.append({"tolerance": tol, "status": "exception: %r" % e})
            continue
        attempts.append({"tolerance": tol, "status": s["status"],
                         "iterations": s.get("iterations")})
        sol, used = s, tol
        if s["status"] == "optimal":
            break
    if sol is None:
        raise RuntimeError("cvxopt failed on every tolerance: %s" % attempts)
    z = np.array(sol["x"]).ravel()
    x = z[:nv]
    d = unpack(spec, x)
    lam = {name: float(np.linalg.eigvalsh(B).max())
           for name, B in relaxed_blocks(d, spec).items()}
    lam["gamma"] = -d.gamma
    t_point = max(lam.values())
    bounds_ok = all(spec.eps_min[i] - 1e-9 <= d.eps[i] <= spec.eps_max[i] + 1e-9
                    for i in range(6) if spec.free[i])
    # The assembled M must equal the affine form at x (two routes inside this script).
    M_affine = F0["M"] + sum(x[v] * Fi[v]["M"] for v in range(nv))
    affine_gap = float(np.abs(M_affine - assemble_M(d, spec)).max())
    result = {
        "spec": spec.describe(),
        "status": sol["status"],
        "tolerance": used,
        "attempts": attempts,
        "t_star": float(sol["primal objective"]),
        "t_dual": float(sol["dual objective"]),
        "t_point": t_point,
        "lambda_max_at_x": lam,
        "eps_bounds_hold": bounds_ok,
        "affine_vs_assembled_max_abs": affine_gap,
        "x_norm2": float(np.linalg.norm(x)),
        "feasible": bool(t_point < 0 and sol["status"] == "optimal"),
        "eps_at_solution": d.eps,
    }
    if result["feasible"]:
        result["decision"] = decision_json(d)
    return result


def decision_json(d):
    L1 = np.linalg.solve(d.P1, d.X)    # L1 = P1^-1 X     (Theorem 1)
    L2 = np.linalg.solve(d.P3, d.Y.T)  # L2 = P3^-1 Y^T   (Theorem 1)
    return {"P1": d.P1.tolist(), "P2": d.P2.tolist(), "P3": d.P3.tolist(), "X": d.X.tolist(),
            "Y": d.Y.tolist(), "gamma": d.gamma, "epsilon": d.eps,
            "L1": L1.tolist(), "L2": L2.tolist()}


# ---- independent scalar routes (n = 1, fixed eps) -----------------------------------------
#
# Schur complement of M - tI with respect to its diagonal blocks 3..10 (all -eps_j - t < 0
# for t > -min eps): block row 1 meets columns 3..6 (X^T, P2, Y, P2 against eps5, eps6,
# eps6, eps3), block row 2 meets columns 7..10 (P2^T, P3, 1, 1 against eps5, eps4, eps1,
# eps2), disjoint sets, so with a_j = eps_j + t
#   S11 = -2x + (eps3 + eps4) M1 + gamma - t + x^2/a5 + p2^2/a6 + y^2/a6 + p2^2/a3
#   S22 = 2 p2 + (eps3 + eps4) M2 + gamma - t + p2^2/a5 + p3^2/a4 + 1/a1 + 1/a2
#   S12 = p1 - y
# and M <= tI iff S <= 0. Side conditions: [[p1 + t, p2], [p2, p3 + t]] >= 0, p1 >= eps5 - t,
# p3 >= eps6 - t, gamma >= -t.
#
# Closed-form lower bound. S22 <= 0 is necessary. min over p2 of 2 p2 + p2^2/a5 is -a5
# (at p2 = -a5); gamma >= -t; p3^2 >= (eps6 - t)^2 when t <= eps6. So t* >= the least t with
#   -a5 + (eps3 + eps4) M2 - 2t + (eps6 - t)^2/a4 + 1/a1 + 1/a2 <= 0.
# With all eps = 1 (a = 1 + t) and M2 = 0.3, times a > 0:
#   -(1 + t)^2 + (0.6 - 2t)(1 + t) + (1 - t)^2 + 2 <= 0  <=>  2 t^2 + 5.4 t - 2.6 >= 0,
# so t* >= (-5.4 + sqrt(49.96)) / 4 = 0.417050... > 0: infeasible. The same argument for
# any n (sym(P2) + P2^T P2/eps5 = (P2 + eps5 I)^T (P2 + eps5 I)/eps5 - eps5 I >= -eps5 I)
# shows (31) infeasible whenever 1/eps1 + 1/eps2 + (eps3 + eps4) M2 + eps6^2/eps4 >= eps5,
# in particular for eps all 1 and every M1, M2 >= 0, in both layouts.
#
# No eps at all rescues M2 >= 1/4 (the paper has M2 = 0.3). Strict feasibility needs S < 0
# with p1 > eps5, p3 > eps6. Bound S11 >= -eps5 + y^2/eps6 =: -A (min over x; drop the other
# nonnegative terms) and S22 >= -eps5 + eps4 M2 + eps6^2/eps4 >= -eps5 + 2 eps6 s =: -B
# (min over p2, p3 > eps6, AM-GM; s = sqrt(M2); 1/eps1 + 1/eps2, M1 and gamma dropped), so
# A, B > 0 and (p1 - y)^2 < S11 S22 <= A B. With beta = eps6/eps5 < 1/(2s) <= 1 and
# 0 <= y < eps5 sqrt(beta) < eps5 < p1 (y < 0 is worse): (eps5 - y)^2 < A B, i.e. with
# eta = y/eps5 and k = 1 - 2 beta s in (0, 1]:  (1 - eta)^2 < (1 - eta^2/beta) k.
# The maximum over eta of the difference is k - 1 + beta/(beta + k), positive iff
# 2s (beta + k) < 1 iff 2s beta (1 - 2s) < 1 - 2s, which for s >= 1/2 means beta > 1/(2s):
# a contradiction. So (31) is infeasible for M2 >= 1/4 whatever eps (and n, and layout).
# The numbers agree: with free eps the optimal t* is positive and proportional to the lower
# eps bound (t* -> 0+ as the bounds widen; cvxopt drives eps1, eps2 to the top bound).

def scalar_tstar_lower_bound(eps, M2):
    e1, e2, e3, e4, e5, e6 = eps

    def g(t):
        return (-(e5 + t) + (e3 + e4) * M2 - 2 * t + (e6 - t) ** 2 / (e4 + t)
                + 1 / (e1 + t) + 1 / (e2 + t))

    lo = -min(eps) + 1e-12
    hi = min(e6, 1e6)
    if g(lo) <= 0:
        return lo
    if g(hi) > 0:
        return hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(mid) > 0:
            lo = mid
        else:
            hi = mid
    return lo


def scalar_S(t, v, eps, M1, M2):
    """(S11, S22, S12) of the Schur complement above for n = 1, with x and gamma eliminated:
    x = a5 minimises -2x + x^2/a5 (value -a5), gamma = -t is the least allowed value and S
    increases with gamma."""
    e1, e2, e3, e4, e5, e6 = eps
    a1, a2, a3, a4, a5, a6 = (e + t for e in eps)
    p1, p2, p3, y = v
    s11 = -a5 + (e3 + e4) * M1 - 2 * t + p2 ** 2 / a6 + y ** 2 / a6 + p2 ** 2 / a3
    s22 = 2 * p2 + (e3 + e4) * M2 - 2 * t + p2 ** 2 / a5 + p3 ** 2 / a4 + 1 / a1 + 1 / a2
    return s11, s22, p1 - y


def scalar_tstar_reduced(eps, M1, M2):
    """t* for n = 1 with fixed eps, without any SDP: minimise t over (p1, p2, p3, y, t) subject
    to S <= 0 written as S11 <= 0, S22 <= 0, S11 S22 >= S12^2 (jointly convex set: S is matrix
    convex in (p, y, t), quadratic-over-linear terms) and the side conditions, with scipy
    SLSQP from several starts; only points that satisfy every constraint to 1e-9 count."""
    e1, e2, e3, e4, e5, e6 = eps
    t_min = -min(eps)

    def S(z):
        return scalar_S(z[4], z[:4], eps, M1, M2)

    cons = [
        {"type": "ineq", "fun": lambda z: -S(z)[0]},
        {"type": "ineq", "fun": lambda z: -S(z)[1]},
        {"type": "ineq", "fun": lambda z: S(z)[0] * S(z)[1] - S(z)[2] ** 2},
        {"type": "ineq", "fun": lambda z: z[0] - (e5 - z[4])},
        {"type": "ineq", "fun": lambda z: z[2] - (e6 - z[4])},
        {"type": "ineq", "fun": lambda z: (z[0] + z[4]) * (z[2] + z[4]) - z[1] ** 2},
        {"type": "ineq", "fun": lambda z: z[4] - t_min - 1e-9},
    ]
    best = math.inf
    t0 = max(scalar_tstar_lower_bound(eps, M2), t_min + 1e-6) + 1.0
    for start in ([e5, -0.5, e6, e5], [2 * e5, 0.0, e6, 0.5 * e5], [e5, -1.0, 2 * e6, 0.0],
                  [3 * e5, -0.2, e6, e5]):
        z0 = np.r_[np.array(start, dtype=float), t0]
        r = minimize(lambda z: z[4], z0, method="SLSQP", constraints=cons,
                     options={"ftol": 1e-15, "maxiter": 5000})
        z = r.x
        if all(c["fun"](z) >= -1e-9 for c in cons):
            best = min(best, float(z[4]))
    return best


# ---- the fixture table --------------------------------------------------------------------

def paper(n=4, layout="corrected"):
    return Spec(n=n, M1=0.2, M2=0.3, layout=layout)


def all_free(spec, lo=0.01, hi=1000.0, which=(1, 2, 3, 4, 5, 6)):
    for i in which:
        spec.free[i - 1] = True
        spec.eps_min[i - 1] = lo
        spec.eps_max[i - 1] = hi
    return spec


def table_cases():
    cases = []
    for layout in ("corrected", "as-printed"):
        for n in (4, 2, 1):
            cases.append(("paper_eps_fixed_1_n%d_%s" % (n, layout), paper(n, layout)))
        for n in (4, 2, 1):
            cases.append(("paper_eps_free_all_n%d_%s" % (n, layout), all_free(paper(n, layout))))
        for n in (4, 1):
            cases.append(("paper_eps12_fixed_1_eps3456_free_n%d_%s" % (n, layout),
                          all_free(paper(n, layout), which=(3, 4, 5, 6))))
        for n in (4, 1):
            s = all_free(paper(n, layout))
            s.M1 = s.M2 = 0.01
            cases.append(("small_M_0.01_eps_free_all_n%d_%s" % (n, layout), s))
    # problems/default.json: M1 = M2 = 0.01, eps1 = eps2 = 1 fixed, eps3..eps6 free.
    s = all_free(paper(4, "corrected"), which=(3, 4, 5, 6))
    s.M1 = s.M2 = 0.01
    cases.append(("default_problem_n4_corrected", s))
    # Inside the (M1, M2) frontier of the README's worked example, where the last centring
    # used to stall at the rounding floor for 200 Newton iterations (tests/test_reference.cpp).
    for M1, M2 in ((0.025, 0.025), (0.01, 0.035)):
        s = all_free(paper(1, "corrected"))
        s.M1, s.M2 = M1, M2
        cases.append(("near_frontier_M1_%g_M2_%g_eps_free_all_n1_corrected" % (M1, M2), s))
    return cases


def write_table(path):
    out = {
        "generator": "scripts/reference_lmi.py table",
        "solver": "cvxopt.solvers.sdp %s (numpy %s, scipy %s)"
                  % (cvxopt.__version__, np.__version__, scipy.__version__),
        "tolerance_ladder": list(TOLERANCE_LADDER),
        "semantics": "feasp: minimise t s.t. relaxed blocks <= tI, eps bounds hard, no radius;"
                     " strictly feasible iff t_star < 0",
        "accuracy": "t_star, t_dual and t_point agree to ~1e-9 in every case; for n = 1 the "
                    "SDP-free scalar reduction agrees to ~1e-8",
        "cases": [],
    }
    for name, spec in table_cases():
        r = solve(spec)
        entry = {"name": name, **r}
        entry.pop("lambda_max_at_x")
        if not any(spec.free):
            entry.pop("eps_at_solution")
        if "decision" in entry:
            entry.pop("eps_at_solution")  # decision.epsilon holds them
        if spec.n == 1:
            # For free eps: t* with eps fixed at cvxopt's optimal eps is the same t*.
            eps = r["eps_at_solution"]
            entry["t_star_scalar_reduction"] = scalar_tstar_reduced(eps, spec.M1, spec.M2)
            entry["t_star_closed_form_lower_bound"] = scalar_tstar_lower_bound(eps, spec.M2)
        print("%-48s status=%-8s tol=%.0e t*=% .10f t_dual=% .10f t_point=% .10f %s%s"
              % (name, r["status"], r["tolerance"], r["t_star"], r["t_dual"], r["t_point"],
                 "feasible" if r["feasible"] else "infeasible",
                 " scalar_reduction=% .10f" % entry["t_star_scalar_reduction"]
                 if spec.n == 1 else ""), file=sys.stderr)
        out["cases"].append(entry)
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


def parse_list(text, conv=float):
    return [conv(v) for v in text.split(",") if v != ""]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("solve")
    s.add_argument("--n", type=int, default=4)
    s.add_argument("--M1", type=float, default=0.2)
    s.add_argument("--M2", type=float, default=0.3)
    s.add_argument("--layout", choices=("corrected", "as-printed"), default="corrected")
    s.add_argument("--eps", default="1,1,1,1,1,1", help="six values (fixed ones are used)")
    s.add_argument("--free", default="", help="indices 1..6 of free eps, e.g. 3,4,5,6")
    s.add_argument("--eps-min", type=float, default=0.01)
    s.add_argument("--eps-max", type=float, default=1000.0)
    s.add_argument("--radius", type=float, default=None)
    t = sub.add_parser("table")
    t.add_argument("--out", default="tests/data/reference_tstar.json")
    args = ap.parse_args(argv)
    if args.command == "table":
        write_table(args.out)
        return 0
    eps = parse_list(args.eps)
    if len(eps) != 6:
        ap.error("--eps needs six values")
    spec = Spec(n=args.n, M1=args.M1, M2=args.M2, layout=args.layout, eps=eps,
                radius=args.radius)
    all_free(spec, args.eps_min, args.eps_max, which=parse_list(args.free, int))
    r = solve(spec)
    print("cvxopt %s status: %s" % (cvxopt.__version__, r["status"]), file=sys.stderr)
    json.dump(r, sys.stdout, indent=1)
    sys.stdout.write("\n")
    return 0 if r["status"] == "optimal" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
