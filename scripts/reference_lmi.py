#!/usr/bin/python3
"""Independent reference solver for LMI (31) of MODEL.md section 4 and its sound, polytopic and
decay-rate forms (4b, 4c, CONTRACT.md) (cvxopt SDP, and CSDP as a second route).

Written from MODEL.md and CONTRACT.md alone, sharing no code with the C++ tool, so that its t*
values can be used as fixtures (tests/data/reference_tstar.json, tests/data/reference_forms.json)
for the tool's own solver.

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

The forms of issues 14 and 15 (`reference_lmi.py forms`, tests/data/reference_forms.json),
built from a problem document as CONTRACT.md defines it (form_spec_from_problem is the only
reader; every fixture case carries its complete document):
  * data: M1 = 0 and M2 = max over the 8 corners of the rate box of sigma_max(D(w))^2 (MODEL.md
    4a, numpy SVD, not rounded up: the tool rounds up, which moves t* by ~1e-16); delta =
    sigma_max(U) with U of MODEL.md 4b (numpy SVD); or typed-in M1, M2, delta.
  * sound form (MODEL.md 4b): the corrected 10-block M plus (1,11) P1, (11,11) -eps7 I,
    (2,12) P2^T, (12,12) -eps8 I, Pi22 += (eps7 + eps8) delta^2 I (12n x 12n).
  * polytopic bound (MODEL.md 4c, n = 4 only): one M block per vertex D_v (64), each (31)
    without blocks 6 and 8 and without the (eps3 + eps4) M terms, with P2 D_v added to block
    (1,2) and sym(P3 D_v) to block (2,2); with the sound form the blocks 11, 12 appended
    (8n x 8n, 10n x 10n). D_v: row p of the 4x4 D is (0, 0, a1 r, a1 q), row q (0, a2 r, 0,
    a2 p), row r (0, a3 q, a3 p, 0), each row at the 4 sign patterns of its two rates; a1, a2,
    a3 from the airframe (MODEL.md 4a). eps3, eps4 are not variables then (null in lmi.epsilon).
  * lmi.decay_rate alpha: (1,1) += 2 alpha P1, (1,2) += 2 alpha P2, (2,2) += 2 alpha P3 of every
    M block.
  * relaxed by t: every M block, -P, eps5 I - P1, eps6 I - P3, -gamma; eps bounds hard; no
    radius. x_norm2 is recorded per route; where it exceeds 1e5 (the polytopic cases: P3's
    altitude entry enters no vertex block, only P > 0 and P3 > eps6 I, so the solvers let it
    grow) the case also carries radius_check, CSDP under the tool's default |x|_2 <= 1e9 (one
    more SDP block [[R, x^T], [x, R I]] >= 0), whose t* must agree.
  Each block is assembled with numpy from the decision matrices (form_M); its affine form in
  x is read off at zero and at unit vectors (form_affine). Two routes solve the same program:
  * cvxopt: cvxopt.solvers.sdp, abstol = reltol = feastol = the first of 1e-9, 1e-8, 1e-7 that
    reports 'optimal' (every attempt recorded);
  * csdp: the csdp binary (Debian coinor-csdp 6.2.0) on an SDPA-sparse file written by
    write_sdpa (y = (x, t); one SDP block per relaxed block, one diagonal block for gamma + t
    >= 0 and the eps bounds), param.csdp axtol = atytol = objtol = 1e-9, perturbobj = 0; t* is
    the last entry of y in the solution file (full precision).
  Per route: status, tolerance, t_star (the solver's objective), t_point (max lambda_max of
  the relaxed blocks and -gamma at the returned x, recomputed with numpy), eps_bounds_hold,
  the free eps at the solution, seconds. A case's t_star/t_point are cvxopt's when it reports
  'optimal', else csdp's; routes_max_abs_difference is the spread of the routes' t*.

`reference_lmi.py frontier attitude|rates ...`: the largest uniform box (attitude: phi_max =
theta_max = s with the rate box --rates; rates: p = q = r = s, with --attitude for the sound
form) with t* < 0, by bisection on the sign of t* between --lo and --hi to --tol, eps1 = eps2 =
1, the others free in [0.01, --eps-max]; --route csdp for the polytopic bound (seconds per solve
instead of tens); --channels 1 solves the typed-in data of the same boxes reduced. The
fixture's "frontiers" are FIXTURE_FRONTIERS run this way: each records the bracket [scale_lo,
scale_hi] (scale_lo feasible with t_lo < 0, scale_hi not, t_hi >= 0; certifiable false when even
lo is infeasible), the route and the eps.

Usage:
    reference_lmi.py solve [--n 4] [--M1 0.2] [--M2 0.3] [--layout corrected|as-printed]
                           [--eps 1,1,1,1,1,1] [--free 3,4,5,6] [--eps-min 0.01]
                           [--eps-max 1000] [--radius R]
    reference_lmi.py table [--out tests/data/reference_tstar.json]
    reference_lmi.py forms [--out tests/data/reference_forms.json]
    reference_lmi.py solve-problem PROBLEM.json [--route cvxopt|csdp|both]
    reference_lmi.py sdpa PROBLEM.json -o FILE.dat-s
    reference_lmi.py frontier attitude|rates --lo A --hi B [--tol 1e-4] [--rates p,q,r]
                     [--attitude phi,theta] [--form paper|sound] [--rate-bound norm|polytopic]
                     [--eps-max 1000] [--channels N] [--route cvxopt|csdp]
Needs the Debian python (numpy, scipy, cvxopt) and, for the csdp route, coinor-csdp; the pyenv
python3 on PATH lacks them.
"""
import argparse
import itertools
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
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


# ==== the forms of issues 14 and 15: sound (MODEL.md 4b), polytopic (4c), decay rate ========
#
# Everything below is built from MODEL.md 4, 4a, 4b, 4c and CONTRACT.md alone (no code of the
# C++ tool), from a problem document as the tool reads it, so that a fixture's "problem" and
# the program solved here cannot drift apart (form_spec_from_problem is the only parser).

EPS_COUNT = 8
FORM_TOLERANCE_LADDER = (1e-9, 1e-8, 1e-7)
CSDP_PARAMS = "axtol=1e-9\natytol=1e-9\nobjtol=1e-9\nperturbobj=0\n"


def airframe_coefficients(inertia):
    """a1, a2, a3 of MODEL.md 4a: p' <- a1 q r, q' <- a2 p r, r' <- a3 p q."""
    Jxx, Jyy, Jzz = inertia
    return (Jyy - Jzz) / Jxx, (Jzz - Jxx) / Jyy, (Jxx - Jyy) / Jzz


def m2_of_rate_box(inertia, rates):
    """MODEL.md 4a: M2 = max over the 8 corners w of the box of sigma_max(D(w))^2 (D 3x3)."""
    a1, a2, a3 = airframe_coefficients(inertia)
    best = 0.0
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        p, q, r = (s * w for s, w in zip(signs, rates))
        D = np.array([[0, a1 * r, a1 * q], [a2 * r, 0, a2 * p], [a3 * q, a3 * p, 0]])
        best = max(best, float(np.linalg.svd(D, compute_uv=False)[0] ** 2))
    return best


def delta_of_attitude_box(attitude):
    """MODEL.md 4b: delta = sigma_max(U), U the entrywise bound of |H(Omega) - I| on the box."""
    ph, th = attitude
    U = np.array([[0.0, math.sin(ph) * math.tan(th), math.tan(th)],
                  [0.0, 1.0 - math.cos(ph), math.sin(ph)],
                  [0.0, math.sin(ph) / math.cos(th), max(1.0 - math.cos(ph), 1.0 / math.cos(th) - 1.0)]])
    return float(np.linalg.svd(U, compute_uv=False)[0])


def polytope_vertices(inertia, rates):
    """MODEL.md 4c: the 64 vertex matrices D_v (4x4, altitude row and column 0), named by the
    six signs of the row vertices: row p by the signs of (q, r), row q of (p, r), row r of
    (p, q). Row p of D is (0, 0, a1 r, a1 q), row q (0, a2 r, 0, a2 p), row r (0, a3 q, a3 p, 0)."""
    a1, a2, a3 = airframe_coefficients(inertia)
    pm, qm, rm = rates
    out = []
    for s in itertools.product((1, -1), repeat=6):
        q1, r1, p2, r2, p3, q3 = (sg * v for sg, v in zip(s, (qm, rm, pm, rm, pm, qm)))
        D = np.zeros((4, 4))
        D[1, 2], D[1, 3] = a1 * r1, a1 * q1
        D[2, 1], D[2, 3] = a2 * r2, a2 * p2
        D[3, 1], D[3, 2] = a3 * q3, a3 * p3
        out.append(("M[%s]" % "".join("+" if v > 0 else "-" for v in s), D))
    return out


@dataclass
class FormSpec:
    n: int = 4
    form: str = "paper"           # "paper" (31) | "sound" (MODEL.md 4b)
    rate_bound: str = "norm"      # "norm" (M2, eps3/eps4 blocks) | "polytopic" (MODEL.md 4c)
    layout: str = "corrected"
    M1: float = 0.0
    M2: float = 0.0
    delta: float = 0.0
    alpha: float = 0.0            # lmi.decay_rate
    vertices: list = field(default_factory=list)   # [(name, D_v)] for the polytopic bound
    eps: List[Optional[float]] = field(default_factory=lambda: [1.0] * EPS_COUNT)
    free: List[bool] = field(default_factory=lambda: [False] * EPS_COUNT)
    eps_min: List[float] = field(default_factory=lambda: [0.0] * EPS_COUNT)
    eps_max: List[float] = field(default_factory=lambda: [0.0] * EPS_COUNT)
    radius: Optional[float] = None  # |x|_2 <= R as one more SDP block; None: no bound

    def used(self):
        """Indices 0..7 of the eps this form uses."""
        idx = [0, 1, 4, 5] if self.rate_bound == "polytopic" else [0, 1, 2, 3, 4, 5]
        if self.form == "sound":
            idx += [6, 7]
        return sorted(idx)

    def free_indices(self):
        return [i for i in self.used() if self.free[i]]


def form_spec_from_problem(doc):
    """The program a problem document describes (CONTRACT.md's fields)."""
    lmi = doc["lmi"]
    inertia = doc["airframe"]["inertia"]
    lip = lmi.get("lipschitz")
    spec = FormSpec(n=lmi.get("channels", 4), layout=lmi.get("layout", "corrected"),
                    alpha=float(lmi.get("decay_rate", 0.0)))
    has_attitude = lip is not None and "attitude" in lip
    spec.form = lmi.get("form", "sound" if has_attitude else "paper")
    spec.rate_bound = lmi.get("rate_bound", "norm")
    if lip is not None:
        spec.M1 = 0.0
        spec.M2 = m2_of_rate_box(inertia, lip["rates"])
        if spec.form == "sound":
            spec.delta = delta_of_attitude_box(lip["attitude"])
    else:
        spec.M1, spec.M2 = float(lmi["M1"]), float(lmi["M2"])
        if spec.form == "sound":
            spec.delta = float(lmi["delta"])
    if spec.form == "sound" and spec.layout != "corrected":
        raise ValueError("lmi.layout: the sound form needs the corrected layout")
    if spec.rate_bound == "polytopic":
        if lip is None or spec.layout != "corrected" or spec.n != 4:
            raise ValueError("lmi.rate_bound: polytopic needs lmi.lipschitz.rates, corrected layout, 4 channels")
        spec.vertices = polytope_vertices(inertia, lip["rates"])
    used = spec.used()
    length = 8 if spec.form == "sound" else 6
    eps = lmi.get("epsilon")
    if eps is None:
        eps = [1 if i in used else None for i in range(length)]
    if isinstance(eps, dict):
        eps = [eps if i in used else None for i in range(length)]
    if len(eps) != length:
        raise ValueError("lmi.epsilon: the %s form takes %d entries" % (spec.form, length))
    for i, e in enumerate(eps):
        if i not in used:
            if e is not None:
                raise ValueError("lmi.epsilon[%d]: must be null with the polytopic bound" % i)
            spec.eps[i] = None
        elif isinstance(e, dict):
            spec.free[i], spec.eps_min[i], spec.eps_max[i] = True, float(e["min"]), float(e["max"])
        else:
            spec.eps[i] = float(e)
    return spec


def form_variable_count(spec):
    n = spec.n
    return 2 * len(sym_pairs(n)) + 3 * n * n + 1 + len(spec.free_indices())


def form_unpack(spec, x, linear_part=False):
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

    P1, P2, P3, X, Y = sym(), full(), sym(), full(), full()
    gamma = float(x[k])
    k += 1
    eps = [0.0] * EPS_COUNT
    for i in spec.used():
        if spec.free[i]:
            eps[i] = float(x[k])
            k += 1
        else:
            eps[i] = 0.0 if linear_part else spec.eps[i]
    return Decision(P1, P2, P3, X, Y, gamma, eps)


def form_M(d, spec, D=None, constant=True):
    """One M block: (31) (MODEL.md 4) with the sound blocks of 4b, the polytopic changes of
    4c for a vertex matrix D, and the decay-rate terms of CONTRACT.md. Block numbers are those
    of MODEL.md; absent blocks (6 and 8 with the polytopic bound, 11 and 12 without the sound
    form) are dropped and the rest packed in order."""
    n = spec.n
    I = np.eye(n)
    e1, e2, e3, e4, e5, e6, e7, e8 = d.eps
    poly = D is not None
    sound = spec.form == "sound"
    a = spec.alpha
    one = 1.0 if constant else 0.0
    Pi11 = -(d.X + d.X.T) + d.gamma * I + 2 * a * d.P1
    Pi22 = (d.P2 + d.P2.T) + d.gamma * I + 2 * a * d.P3
    B12 = d.P1 - d.Y + 2 * a * d.P2
    if not poly:
        Pi11 = Pi11 + (e3 + e4) * spec.M1 * I
        Pi22 = Pi22 + (e3 + e4) * spec.M2 * I
    else:
        B12 = B12 + d.P2 @ D
        Pi22 = Pi22 + d.P3 @ D + (d.P3 @ D).T
    if sound:
        Pi22 = Pi22 + (e7 + e8) * spec.delta ** 2 * I
    B15 = d.Y.T if spec.layout == "as-printed" else d.Y
    upper = {(1, 1): Pi11, (1, 2): B12, (1, 3): d.X.T, (1, 4): d.P2, (1, 5): B15,
             (2, 2): Pi22, (2, 7): d.P2.T, (2, 9): one * I, (2, 10): one * I,
             (3, 3): -e5 * I, (4, 4): -e6 * I, (5, 5): -e6 * I, (7, 7): -e5 * I,
             (9, 9): -e1 * I, (10, 10): -e2 * I}
    present = [1, 2, 3, 4, 5, 7, 9, 10]
    if not poly:
        upper.update({(1, 6): d.P2, (2, 8): d.P3, (6, 6): -e3 * I, (8, 8): -e4 * I})
        present += [6, 8]
    if sound:
        upper.update({(1, 11): d.P1, (11, 11): -e7 * I, (2, 12): d.P2.T, (12, 12): -e8 * I})
        present += [11, 12]
    pos = {b: k for k, b in enumerate(sorted(present))}
    m = len(present) * n
    M = np.zeros((m, m))
    for (r, c), blk in upper.items():
        R, C = pos[r] * n, pos[c] * n
        M[R:R + n, C:C + n] = blk
        if r != c:
            M[C:C + n, R:R + n] = blk.T
    return M


def form_relaxed_blocks(d, spec, constant=True):
    """Every block relaxed by t (feasp): the M block(s), -P, eps5 I - P1, eps6 I - P3."""
    if spec.rate_bound == "polytopic":
        blocks = {name: form_M(d, spec, D, constant) for name, D in spec.vertices}
    else:
        blocks = {"M": form_M(d, spec, None, constant)}
    I = np.eye(spec.n)
    blocks["P"] = -np.block([[d.P1, d.P2], [d.P2.T, d.P3]])
    blocks["P1-eps5"] = d.eps[4] * I - d.P1
    blocks["P3-eps6"] = d.eps[5] * I - d.P3
    return blocks


def form_affine(spec):
    """F_k(x) = F_k0 + sum_i x_i F_ki for every relaxed block (each F_ki the linear part at a
    unit vector), plus the LP rows g0 + G x' >= 0 over x' = (x, t): gamma + t >= 0 and the
    hard eps bounds."""
    nv = form_variable_count(spec)
    F0 = form_relaxed_blocks(form_unpack(spec, np.zeros(nv)), spec, constant=True)
    Fi = []
    for v in range(nv):
        e = np.zeros(nv)
        e[v] = 1.0
        Fi.append(form_relaxed_blocks(form_unpack(spec, e, linear_part=True), spec, constant=False))
    gamma_index = 2 * len(sym_pairs(spec.n)) + 3 * spec.n * spec.n
    lp_G, lp_h = [], []          # rows: lp_G . (x, t) >= lp_h
    row = np.zeros(nv + 1)
    row[gamma_index] = row[nv] = 1.0
    lp_G.append(row)
    lp_h.append(0.0)
    for k, i in enumerate(spec.free_indices()):
        lo = np.zeros(nv + 1)
        lo[gamma_index + 1 + k] = 1.0
        lp_G.append(lo)
        lp_h.append(spec.eps_min[i])
        hi = np.zeros(nv + 1)
        hi[gamma_index + 1 + k] = -1.0
        lp_G.append(hi)
        lp_h.append(-spec.eps_max[i])
    return F0, Fi, np.array(lp_G), np.array(lp_h)


def form_check_point(spec, x):
    """t_point = max lambda_max over the relaxed blocks (and -gamma) at x, recomputed with
    numpy, and whether the hard eps bounds hold at x."""
    d = form_unpack(spec, x)
    lam = max(float(np.linalg.eigvalsh(B).max()) for B in form_relaxed_blocks(d, spec).values())
    t_point = max(lam, -d.gamma)
    ok = all(spec.eps_min[i] - 1e-9 <= d.eps[i] <= spec.eps_max[i] + 1e-9 for i in spec.free_indices())
    return t_point, ok, d


def form_solve_cvxopt(spec, ladder=FORM_TOLERANCE_LADDER, affine=None):
    """cvxopt.solvers.sdp on the program; the first tolerance of the ladder that reports
    'optimal' is kept (every attempt recorded)."""
    F0, Fi, lp_G, lp_h = affine or form_affine(spec)
    nv = len(Fi)
    Gs, hs = [], []
    for name in F0:
        m = F0[name].shape[0]
        G = np.zeros((m * m, nv + 1))
        for v in range(nv):
            G[:, v] = Fi[v][name].flatten(order="F")
        G[:, nv] = -np.eye(m).flatten(order="F")
        Gs.append(matrix(G))
        hs.append(matrix(-F0[name]))
    if spec.radius is not None:
        # |x|_2 <= R as [[R, x^T], [x, R I]] >= 0 (Schur: R^2 - |x|^2 >= 0)
        m = nv + 1
        G = np.zeros((m * m, nv + 1))
        for v in range(nv):
            E = np.zeros((m, m))
            E[0, v + 1] = E[v + 1, 0] = -1.0
            G[:, v] = E.flatten(order="F")
        Gs.append(matrix(G))
        hs.append(matrix(spec.radius * np.eye(m)))
    c = matrix(np.r_[np.zeros(nv), 1.0])
    Gl, hl = matrix(-lp_G), matrix(-lp_h)
    attempts, sol, used = [], None, None
    start = time.perf_counter()
    for tol in ladder:
        opts = {"abstol": tol, "reltol": tol, "feastol": tol, "maxiters": 500, "show_progress": False}
        try:
            s = solvers.sdp(c, Gl=Gl, hl=hl, Gs=Gs, hs=hs, options=opts)
        except (ArithmeticError, ValueError) as e:
            attempts.append({"tolerance": tol, "status": "exception: %r" % e})
            continue
        attempts.append({"tolerance": tol, "status": s["status"], "iterations": s.get("iterations")})
        sol, used = s, tol
        if s["status"] == "optimal":
            break
    seconds = time.perf_counter() - start
    if sol is None:
        return {"solver": "cvxopt.solvers.sdp %s" % cvxopt.__version__, "status": "failed",
                "attempts": attempts}
    x = np.array(sol["x"]).ravel()[:nv]
    t_point, ok, d = form_check_point(spec, x)
    return {"solver": "cvxopt.solvers.sdp %s" % cvxopt.__version__, "status": sol["status"],
            "tolerance": used, "attempts": attempts, "t_star": float(sol["primal objective"]),
            "t_dual": float(sol["dual objective"]), "t_point": t_point, "eps_bounds_hold": ok,
            "eps_at_solution": [d.eps[i] for i in spec.free_indices()],
            "x_norm2": float(np.linalg.norm(x)), "seconds": seconds}


def write_sdpa(spec, path, affine=None):
    """The program as an SDPA-sparse file for CSDP: min c.y s.t. sum_i y_i F_i - F_0 >= 0 with
    y = (x, t). Each relaxed block F(x) <= t I becomes t I - F_0k - sum x_i F_ki >= 0 (SDPA
    F_i = -F_ki, F_t = I, F_0 = F_0k); the LP rows form one diagonal block."""
    F0, Fi, lp_G, lp_h = affine or form_affine(spec)
    nv = len(Fi)
    names = list(F0)
    sizes = [F0[nm].shape[0] for nm in names] + ([nv + 1] if spec.radius is not None else []) + [-len(lp_h)]
    lines = ["\"helisynth reference_lmi.py: feasp program, y = (x, t)\"", str(nv + 1), str(len(sizes)),
             " ".join(str(s) for s in sizes), " ".join(repr(v) for v in np.r_[np.zeros(nv), 1.0])]

    def emit(mat_index, block_index, A):
        iu, ju = np.nonzero(np.triu(A))
        for i, j in zip(iu, ju):
            lines.append("%d %d %d %d %r" % (mat_index, block_index, i + 1, j + 1, float(A[i, j])))

    for b, nm in enumerate(names, start=1):
        emit(0, b, F0[nm])
        for v in range(nv):
            emit(v + 1, b, -Fi[v][nm])
        emit(nv + 1, b, np.eye(F0[nm].shape[0]))
    lpb = len(names) + 1
    if spec.radius is not None:  # [[R, x^T], [x, R I]] >= 0: F_0 = -R I, F_i = E_0i + E_i0
        for i in range(nv + 1):
            lines.append("0 %d %d %d %r" % (lpb, i + 1, i + 1, -float(spec.radius)))
        for v in range(nv):
            lines.append("%d %d 1 %d 1.0" % (v + 1, lpb, v + 2))
        lpb += 1
    for r in range(len(lp_h)):
        if lp_h[r] != 0.0:
            lines.append("0 %d %d %d %r" % (lpb, r + 1, r + 1, float(lp_h[r])))
        for v in np.nonzero(lp_G[r])[0]:
            lines.append("%d %d %d %d %r" % (v + 1, lpb, r + 1, r + 1, float(lp_G[r, v])))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return nv


def run_csdp(datfile, workdir):
    """The csdp binary on an SDPA-sparse file (param.csdp in its working directory): returns
    (return code, y from the solution file's first line or None, stdout, wall seconds)."""
    sol = os.path.join(workdir, "csdp.sol")
    if os.path.exists(sol):
        os.remove(sol)
    with open(os.path.join(workdir, "param.csdp"), "w") as fh:
        fh.write(CSDP_PARAMS)
    start = time.perf_counter()
    p = subprocess.run(["csdp", datfile, sol], capture_output=True, text=True, cwd=workdir)
    wall = time.perf_counter() - start
    y = None
    if os.path.exists(sol):
        with open(sol) as fh:
            y = [float(v) for v in fh.readline().split()]
    return p.returncode, y, p.stdout, wall


CSDP_CODES = {0: "success", 1: "primal infeasible", 2: "dual infeasible", 3: "partial success",
              4: "maximum iterations", 5: "stuck at edge of primal feasibility",
              6: "stuck at edge of dual feasibility", 7: "lack of progress", 8: "singular",
              9: "NaN or Inf", 10: "program stopped by signal"}


def form_solve_csdp(spec, affine=None):
    """CSDP 6.2 (Debian coinor-csdp) on write_sdpa's file, in a temporary directory."""
    with tempfile.TemporaryDirectory() as tmp:
        dat = os.path.join(tmp, "p.dat-s")
        nv = write_sdpa(spec, dat, affine)
        code, y, out, wall = run_csdp(dat, tmp)
    res = {"solver": "csdp 6.2.0 (%s)" % CSDP_PARAMS.strip().replace("\n", ", "),
           "status": CSDP_CODES.get(code, "code %d" % code), "code": code, "seconds": wall}
    m = re.search(r"Primal objective value:\s*(\S+)", out)
    dm = re.search(r"Dual objective value:\s*(\S+)", out)
    if m and dm:
        # CSDP's "primal" is the max problem (tr(F0 Z)); its dual objective is c.y = t
        res["primal_objective"], res["dual_objective"] = float(m.group(1)), float(dm.group(1))
    if y is None:
        return res
    x = np.array(y[:nv])
    t_point, ok, d = form_check_point(spec, x)
    res.update({"t_star": float(y[nv]), "t_point": t_point, "eps_bounds_hold": ok,
                "eps_at_solution": [d.eps[i] for i in spec.free_indices()],
                "x_norm2": float(np.linalg.norm(x))})
    return res


def form_routes(spec, routes=("cvxopt", "csdp")):
    affine = form_affine(spec)
    out = {}
    if "cvxopt" in routes:
        out["cvxopt"] = form_solve_cvxopt(spec, affine=affine)
    if "csdp" in routes:
        out["csdp"] = form_solve_csdp(spec, affine=affine)
    return out


def route_t(res):
    """(t*, t_point) of a route that reports success, else None."""
    if res.get("status") in ("optimal", "success") and "t_star" in res:
        return res["t_star"], res["t_point"]
    return None


def best_t(routes):
    for name in ("cvxopt", "csdp"):
        if name in routes and route_t(routes[name]):
            return name, route_t(routes[name])
    return None, None


# ---- problem documents of the fixture ----------------------------------------------------

PAPER_AIRFRAME = {"mass": 8, "gravity": 9.81, "inertia": [0.26, 0.35, 0.29]}
FREE = {"min": 0.01, "max": 1000}


def problem(name, rates=None, attitude=None, form=None, rate_bound=None, epsilon=None,
            alpha=None, channels=None, M1=None, M2=None, delta=None, description=None):
    lmi = {}
    if rates is not None:
        lmi["lipschitz"] = {"rates": list(rates)}
        if attitude is not None:
            lmi["lipschitz"]["attitude"] = list(attitude)
    else:
        lmi["M1"], lmi["M2"] = M1, M2
        if delta is not None:
            lmi["delta"] = delta
    for key, val in (("form", form), ("rate_bound", rate_bound), ("epsilon", epsilon),
                     ("decay_rate", alpha), ("channels", channels)):
        if val is not None:
            lmi[key] = val
    lmi["layout"] = "corrected"
    lmi["objective"] = "feasibility"
    doc = {"name": name}
    if description:
        doc["description"] = description
    doc["airframe"] = dict(PAPER_AIRFRAME)
    doc["lmi"] = lmi
    return doc


def eps_list(form, rate_bound, fixed=(), free=FREE, value=1):
    """eps entries: indices (1-based) in `fixed` are `value`, the others of the form free."""
    length = 8 if form == "sound" else 6
    out = []
    for i in range(1, length + 1):
        if rate_bound == "polytopic" and i in (3, 4):
            out.append(None)
        elif i in fixed:
            out.append(value)
        else:
            out.append(dict(free))
    return out


WORKED_RATES = [0.2, 0.2, 0.2]
WORKED_ATTITUDE = [0.1, 0.1]


def polytopic_benchmark_problem():
    return problem(
        "polytopic-0.5", rates=[0.5, 0.5, 0.5], form="paper", rate_bound="polytopic",
        epsilon=eps_list("paper", "polytopic", fixed=(1, 2)),
        description=("Benchmark instance of issue 15 (no controller, no scenario: synth solves the "
                     "LMI only): LMI (31) in the paper form (f1 = I, MODEL.md 4) with the polytopic "
                     "rate bound of MODEL.md 4c, i.e. 64 vertex blocks of 32 x 32 (n = 4, no symmetry "
                     "reduction), vertex matrices D_v from the paper's airframe (m = 8, "
                     "J = diag(0.26, 0.35, 0.29)) over the uniform rate box |p|, |q|, |r| <= 0.5 rad/s; "
                     "eps1 = eps2 = 1 fixed, eps3 and eps4 unused (null), eps5 and eps6 free in "
                     "[0.01, 1000]; corrected layout; feasp semantics. Its t* is recorded in "
                     "tests/data/reference_forms.json (case polytopic_benchmark_0.5), from CVXOPT "
                     "and CSDP by scripts/reference_lmi.py."))


def forms_cases():
    """(name, problem document, note) of tests/data/reference_forms.json."""
    S, P = "sound", "paper"
    cases = []
    worked_eps = eps_list(S, "norm", fixed=(1, 2))
    M2w = m2_of_rate_box(PAPER_AIRFRAME["inertia"], WORKED_RATES)
    dw = delta_of_attitude_box(WORKED_ATTITUDE)
    cases.append(("sound_worked_example_n4", problem(
        "sound_worked_example_n4", rates=WORKED_RATES, attitude=WORKED_ATTITUDE, form=S,
        epsilon=worked_eps),
        "MODEL.md 4b worked example, lipschitz rates and attitude, n = 4 full; must be -0.670445"))
    for n in (1, 2, 4):
        cases.append(("sound_worked_example_typed_n%d" % n, problem(
            "sound_worked_example_typed_n%d" % n, M1=0.0, M2=M2w, delta=dw, form=S,
            epsilon=worked_eps, channels=n),
            "the worked example with typed-in M1 = 0, M2, delta (values from 4a/4b in full "
            "precision) at %d channel(s): the symmetry reduction" % n))
    for n in (1, 4):
        cases.append(("sound_worked_example_delta0_n%d" % n, problem(
            "sound_worked_example_delta0_n%d" % n, M1=0.0, M2=M2w, delta=0.0, form=S,
            epsilon=worked_eps, channels=n),
            "the worked example with delta = 0: MODEL.md 4b gives -0.940784"))
    for n in (1, 4):
        cases.append(("paper_worked_example_data_n%d" % n, problem(
            "paper_worked_example_data_n%d" % n, M1=0.0, M2=M2w, form=P,
            epsilon=eps_list(P, "norm", fixed=(1, 2)), channels=n),
            "the paper form on the worked example's data: MODEL.md 4b gives -0.964885"))
    # sound form, fixed eps. With eps all 1 the sound form is infeasible whatever the data: its
    # blocks 1..10 are the paper form's with Pi22 larger by (eps7 + eps8) delta^2 I, so its t* is
    # at least the paper form's, and the paper form is infeasible for eps all 1 (scalar
    # argument above: 1/eps1 + 1/eps2 + (eps3 + eps4) M2 + eps6^2/eps4 >= eps5). A feasible
    # fixed-eps instance takes other values: here the worked example's CVXOPT optimum, rounded.
    fixed_ok = [1, 1, 365, 1000, 77, 139, 450, 300]
    for n in (1, 4):
        cases.append(("sound_fixed_eps_feasible_n%d" % n, problem(
            "sound_fixed_eps_feasible_n%d" % n, M1=0.0, M2=M2w, delta=dw, form=S,
            epsilon=fixed_ok, channels=n),
            "sound form, worked example's data, every eps fixed (the free optimum rounded): feasible"))
    cases.append(("sound_fixed_eps_feasible_lipschitz_n4", problem(
        "sound_fixed_eps_feasible_lipschitz_n4", rates=WORKED_RATES, attitude=WORKED_ATTITUDE, form=S,
        epsilon=fixed_ok), "the same from the boxes (lmi.lipschitz), n = 4"))
    for n in (1, 4):
        cases.append(("sound_fixed_eps_1_infeasible_n%d" % n, problem(
            "sound_fixed_eps_1_infeasible_n%d" % n, M1=0.0, M2=0.001, delta=0.01, form=S,
            epsilon=[1] * 8, channels=n),
            "sound form, every eps fixed at 1 (tiny M2, delta): infeasible, as for any data"))
    cases.append(("sound_fixed_eps_1_infeasible_lipschitz_n4", problem(
        "sound_fixed_eps_1_infeasible_lipschitz_n4", rates=[0.05, 0.05, 0.05], attitude=[0.02, 0.02],
        form=S, epsilon=[1] * 8), "sound form, every eps 1 (the default), small boxes: infeasible"))
    cases.append(("sound_free_eps_infeasible_n4", problem(
        "sound_free_eps_infeasible_n4", rates=[0.35, 0.3, 0.5], attitude=[0.1, 0.1], form=S,
        epsilon=eps_list(S, "norm", fixed=(1, 2))),
        "sound form, certified.json's rate box, attitude box 0.1 rad, eps3..eps8 free: infeasible"))
    cases.append(("sound_free_eps_infeasible_n1", problem(
        "sound_free_eps_infeasible_n1", M1=0.0, M2=m2_of_rate_box(PAPER_AIRFRAME["inertia"], [0.35, 0.3, 0.5]),
        delta=delta_of_attitude_box([0.1, 0.1]), form=S, epsilon=eps_list(S, "norm", fixed=(1, 2)),
        channels=1), "the same with typed-in data at n = 1"))
    # decay rate. alpha >= 1/2 is infeasible in every form on any data: -sym(X) + X^T X/eps5
    # >= -eps5 I (block (1,3) against -eps5 I), so with P1 > eps5 I and gamma > 0 the Schur
    # complement of block (1,1) exceeds (2 alpha - 1) eps5 I >= 0; the feasible decay cases
    # use smaller alpha.
    for form, alpha in ((S, 0.5), (P, 0.5), (S, 0.02), (P, 0.1)):
        for n in (1, 4):
            kw = dict(attitude=WORKED_ATTITUDE) if form == S else {}
            name = "%s_decay_%g_n%d" % (form, alpha, n)
            if n == 4:
                doc = problem(name, rates=WORKED_RATES, form=form,
                              epsilon=eps_list(form, "norm", fixed=(1, 2)), alpha=alpha, **kw)
            else:
                doc = problem(name, M1=0.0, M2=M2w, delta=dw if form == S else None, form=form,
                              epsilon=eps_list(form, "norm", fixed=(1, 2)), alpha=alpha, channels=1)
            cases.append((name, doc, "lmi.decay_rate %g on the worked example's data" % alpha))
    doc = problem("polytopic_paper_decay_0.1", rates=[0.5, 0.5, 0.5], form=P, rate_bound="polytopic",
                  epsilon=eps_list(P, "polytopic", fixed=(1, 2)), alpha=0.1)
    cases.append((doc["name"], doc, "lmi.decay_rate 0.1 with the polytopic bound (every vertex block)"))
    # polytopic
    for form, tag, rates, att in ((P, "feasible", [0.3, 0.3, 0.3], None),
                                  (P, "infeasible", [1.5, 1.5, 1.5], None),
                                  (S, "feasible", [0.2, 0.2, 0.2], WORKED_ATTITUDE),
                                  (S, "infeasible", [0.5, 0.5, 0.5], WORKED_ATTITUDE)):
        doc = problem("polytopic_%s_%s" % (form, tag), rates=rates, attitude=att, form=form,
                      rate_bound="polytopic", epsilon=eps_list(form, "polytopic", fixed=(1, 2)))
        cases.append((doc["name"], doc, "polytopic (MODEL.md 4c), %s form, uniform rate box %g%s: %s"
                      % (form, rates[0], ", attitude box %s" % att if att else "", tag)))
    for form, side, rates, att in NEAR_FRONTIER:
        doc = problem("polytopic_%s_near_frontier_%s" % (form, side), rates=rates, attitude=att, form=form,
                      rate_bound="polytopic", epsilon=eps_list(form, "polytopic", fixed=(1, 2)))
        cases.append((doc["name"], doc, "polytopic, %s form, uniform rate box %g%s, just %s the "
                      "frontier (`frontier rates`)" % (form, rates[0], ", attitude box %s" % att if att else "",
                                                       side)))
    doc = problem("polytopic_paper_fixed_eps", rates=[0.2, 0.2, 0.2], form=P, rate_bound="polytopic",
                  epsilon=[1, 1, None, None, 1, 1])
    cases.append((doc["name"], doc, "polytopic paper form, eps fixed at the default [1,1,null,null,1,1]"))
    doc = polytopic_benchmark_problem()
    bundled = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "problems",
                           "polytopic-0.5.json")
    with open(bundled) as fh:
        if json.load(fh) != doc:
            raise SystemExit("problems/polytopic-0.5.json differs from polytopic_benchmark_problem()")
    cases.append(("polytopic_benchmark_0.5", doc, "problems/polytopic-0.5.json (issue 15's benchmark), "
                  "which must equal this document"))
    return cases


# Uniform rate boxes just inside the polytopic frontier, from `frontier rates --rate-bound
# polytopic --route csdp` (paper form: 0.9079819 feasible, 0.9079895 not; sound form with the
# attitude box (0.1, 0.1): 0.4338806 feasible, 0.4338898 not), so that |t*| < 1e-3.
NEAR_FRONTIER = [("paper", "inside", [0.90798] * 3, None), ("paper", "outside", [0.90799] * 3, None),
                 ("sound", "inside", [0.43388] * 3, WORKED_ATTITUDE),
                 ("sound", "outside", [0.43389] * 3, WORKED_ATTITUDE)]


def write_forms(path):
    out = {"generator": "scripts/reference_lmi.py forms",
           "semantics": "feasp: minimise t s.t. every relaxed block (M blocks, -P, eps5 I - P1, "
                        "eps6 I - P3, -gamma) <= t I, eps bounds hard, no radius (the tool's "
                        "default |x|_2 <= 1e9 is inactive: x_norm2 is recorded per route); strictly "
                        "feasible iff t_star < 0",
           "routes": {"cvxopt": "cvxopt.solvers.sdp %s, abstol = reltol = feastol = the first of %s "
                                "that reports 'optimal'" % (cvxopt.__version__, list(FORM_TOLERANCE_LADDER)),
                      "csdp": "csdp 6.2.0 (coinor-csdp) on an SDPA-sparse file written by this "
                              "script, param.csdp: %s" % CSDP_PARAMS.strip().replace("\n", ", ")},
           "cases": []}
    for name, doc, note in forms_cases():
        spec = form_spec_from_problem(doc)
        routes = form_routes(spec)
        which, tt = best_t(routes)
        if tt is None:
            raise SystemExit("no route solved %s: %s" % (name, routes))
        ts = [route_t(r)[0] for r in routes.values() if route_t(r)]
        radius_check = None
        if max(r.get("x_norm2", 0.0) for r in routes.values()) > 1e5:
            # Large |x| (e.g. P3's altitude entry, which no polytopic M block contains): solve
            # again under the tool's default radius |x|_2 <= 1e9 (CSDP) to show t* is unchanged.
            spec_r = form_spec_from_problem(doc)
            spec_r.radius = 1e9
            rr = form_solve_csdp(spec_r)
            radius_check = {"radius": 1e9, "route": "csdp", "status": rr["status"],
                            "t_star": rr.get("t_star"), "x_norm2": rr.get("x_norm2"),
                            "abs_difference": abs(rr["t_star"] - tt[0]) if "t_star" in rr else None}
        entry = {"name": name, "problem": doc, "t_star": tt[0], "t_point": tt[1], "t_star_route": which,
                 "routes": routes, "routes_max_abs_difference": max(ts) - min(ts),
                 "data": {"M1": spec.M1, "M2": spec.M2, "delta": spec.delta if spec.form == "sound" else None,
                          "n": spec.n, "form": spec.form, "rate_bound": spec.rate_bound,
                          "decay_rate": spec.alpha},
                 "note": note}
        if radius_check:
            entry["radius_check"] = radius_check
        print("%-40s t*=% .9f (%s) routes: %s  spread %.1e" % (
            name, tt[0], which, "  ".join("%s %s % .9f %.2fs" % (k, r["status"], r.get("t_star", float("nan")),
                                                                   r.get("seconds", 0))
                                          for k, r in routes.items()), entry["routes_max_abs_difference"]),
              file=sys.stderr, flush=True)
        out["cases"].append(entry)
    out["frontiers"] = []
    for kw in FIXTURE_FRONTIERS:
        fr = frontier_run(log=False, **kw)
        print("frontier %s %s %s eps_max %s: %s .. %s" % (fr["scale"], fr["form"], fr["rate_bound"],
              kw.get("eps_max", 1000.0), fr["scale_lo"], fr["scale_hi"]), file=sys.stderr, flush=True)
        out["frontiers"].append(fr)
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


# ---- frontiers ----------------------------------------------------------------------------

def frontier_bisect(make_doc, lo, hi, tol, route="cvxopt", log=True):
    """Largest scale s in [lo, hi] with t*(make_doc(s)) < 0, by bisection on the sign of t*
    (hi must be infeasible). Returns (s_lo, s_hi, t_lo, t_hi); s_lo = t_lo = None when even
    lo is infeasible (no box of this shape is certifiable down to lo)."""
    def t_of(s):
        spec = form_spec_from_problem(make_doc(s))
        r = form_solve_cvxopt(spec) if route == "cvxopt" else form_solve_csdp(spec)
        if not route_t(r):
            raise RuntimeError("%s failed at scale %r: %s" % (route, s, r.get("status")))
        if log:
            print("  s = %.7f  t* = % .9f (%s)" % (s, r["t_star"], route), file=sys.stderr, flush=True)
        return r["t_star"]

    t_lo, t_hi = t_of(lo), t_of(hi)
    if t_lo >= 0:
        return None, lo, None, t_lo  # not even the smallest scale is certifiable
    if t_hi < 0:
        raise RuntimeError("scale %g is still feasible (t* = %g): raise --hi" % (hi, t_hi))
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        t = t_of(mid)
        if t < 0:
            lo, t_lo = mid, t
        else:
            hi, t_hi = mid, t
    return lo, hi, t_lo, t_hi


def parse_list(text, conv=float):
    return [conv(v) for v in text.split(",") if v != ""]


def frontier_run(scale, lo, hi, tol, rates=None, attitude=None, form=None, rate_bound="norm",
                 eps_max=1000.0, channels=None, route="cvxopt", log=True):
    """The largest uniform attitude box (scale 'attitude', rate box `rates`) or rate box (scale
    'rates', attitude box `attitude` for the sound form) with t* < 0; eps1 = eps2 = 1, the
    others free in [0.01, eps_max]. channels: typed-in data of the same boxes at n channels."""
    form = form or ("sound" if scale == "attitude" or attitude else "paper")
    eps = eps_list(form, rate_bound, fixed=(1, 2), free={"min": 0.01, "max": eps_max})
    inertia = PAPER_AIRFRAME["inertia"]

    def make_doc(s):
        r, a = (rates, [s, s]) if scale == "attitude" else ([s, s, s], attitude)
        if channels is not None:
            return problem("frontier", M1=0.0, M2=m2_of_rate_box(inertia, r), form=form,
                           delta=delta_of_attitude_box(a) if form == "sound" else None,
                           epsilon=eps, channels=channels)
        return problem("frontier", rates=r, attitude=a if form == "sound" else None, form=form,
                       rate_bound=rate_bound, epsilon=eps)

    s_lo, s_hi, t_lo, t_hi = frontier_bisect(make_doc, lo, hi, tol, route, log)
    out = {"scale": scale, "form": form, "rate_bound": rate_bound, "eps": eps, "route": route,
           "channels": channels if channels is not None else 4, "tolerance": tol,
           "certifiable": s_lo is not None, "scale_lo": s_lo, "scale_hi": s_hi, "t_lo": t_lo, "t_hi": t_hi}
    if scale == "attitude":
        out["rates"] = rates
        if s_lo is not None:
            out.update({"delta_lo": delta_of_attitude_box([s_lo, s_lo]),
                        "delta_hi": delta_of_attitude_box([s_hi, s_hi])})
    else:
        out["attitude"] = attitude if form == "sound" else None
        if s_lo is not None:
            out.update({"M2_lo": m2_of_rate_box(inertia, [s_lo] * 3), "M2_hi": m2_of_rate_box(inertia, [s_hi] * 3)})
    return out


CERTIFIED_RATES = [0.35, 0.3, 0.5]

# (arguments of frontier_run) of the fixture's "frontiers": issue 14's attitude envelope of
# problems/certified.json's rate box, issue 15's rate envelope norm vs polytopic.
FIXTURE_FRONTIERS = [
    dict(scale="attitude", rates=CERTIFIED_RATES, lo=0.001, hi=0.2, tol=1e-6),
    dict(scale="attitude", rates=CERTIFIED_RATES, lo=0.001, hi=0.2, tol=1e-6, eps_max=100.0),
    dict(scale="attitude", rates=CERTIFIED_RATES, lo=0.001, hi=0.3, tol=1e-5, rate_bound="polytopic", route="csdp"),
    dict(scale="attitude", rates=CERTIFIED_RATES, lo=0.001, hi=0.3, tol=1e-5, rate_bound="polytopic", route="csdp",
         eps_max=100.0),
    dict(scale="rates", form="paper", lo=0.3, hi=0.6, tol=1e-6),
    dict(scale="rates", form="paper", lo=0.5, hi=1.5, tol=1e-5, rate_bound="polytopic", route="csdp"),
    dict(scale="rates", form="sound", attitude=WORKED_ATTITUDE, lo=0.01, hi=0.5, tol=1e-6),
    dict(scale="rates", form="sound", attitude=WORKED_ATTITUDE, lo=0.2, hi=0.5, tol=1e-5, rate_bound="polytopic",
         route="csdp"),
]


def frontier_command(args):
    out = frontier_run(args.scale, args.lo, args.hi, args.tol, rates=parse_list(args.rates),
                       attitude=parse_list(args.attitude) if args.attitude else None, form=args.form,
                       rate_bound=args.rate_bound, eps_max=args.eps_max, channels=args.channels,
                       route=args.route)
    json.dump(out, sys.stdout, indent=1)
    sys.stdout.write("\n")
    return 0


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
    fo = sub.add_parser("forms", help="write tests/data/reference_forms.json")
    fo.add_argument("--out", default="tests/data/reference_forms.json")
    sp = sub.add_parser("solve-problem", help="solve the LMI of a problem document")
    sp.add_argument("problem")
    sp.add_argument("--route", choices=("cvxopt", "csdp", "both"), default="both")
    sd = sub.add_parser("sdpa", help="write a problem document's program as SDPA-sparse")
    sd.add_argument("problem")
    sd.add_argument("-o", "--out", required=True)
    fr = sub.add_parser("frontier", help="largest certifiable uniform box by bisection")
    fr.add_argument("scale", choices=("attitude", "rates"))
    fr.add_argument("--rates", default="0.35,0.3,0.5", help="rate box (scale attitude)")
    fr.add_argument("--attitude", default=None, help="attitude box (scale rates; sound form)")
    fr.add_argument("--form", choices=("paper", "sound"), default=None)
    fr.add_argument("--rate-bound", choices=("norm", "polytopic"), default="norm")
    fr.add_argument("--eps-max", type=float, default=1000.0)
    fr.add_argument("--channels", type=int, default=None,
                    help="solve at n channels with typed-in M2 (and delta), norm bound only")
    fr.add_argument("--lo", type=float, required=True)
    fr.add_argument("--hi", type=float, required=True)
    fr.add_argument("--tol", type=float, default=1e-4)
    fr.add_argument("--route", choices=("cvxopt", "csdp"), default="cvxopt")
    args = ap.parse_args(argv)
    if args.command == "table":
        write_table(args.out)
        return 0
    if args.command == "forms":
        write_forms(args.out)
        return 0
    if args.command in ("solve-problem", "sdpa"):
        with open(args.problem) as fh:
            spec = form_spec_from_problem(json.load(fh))
        if args.command == "sdpa":
            write_sdpa(spec, args.out)
            return 0
        routes = form_routes(spec, ("cvxopt", "csdp") if args.route == "both" else (args.route,))
        json.dump(routes, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0 if best_t(routes)[1] else 1
    if args.command == "frontier":
        return frontier_command(args)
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
