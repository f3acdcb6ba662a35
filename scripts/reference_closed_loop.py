#!/usr/bin/python3
"""Independent reference for the closed loop of MODEL.md sections 1-5 (plant, observer,
barrier-Lyapunov controller and its quadratic baseline), integrated with scipy.

Written from MODEL.md alone; it shares no code with the C++ tool and does not read its
sources, so its numbers can be fixtures (tests/data/reference_closed_loop.json) for the
tool's replay.

State (16): x1 = (h, phi, theta, psi), x2 = (v, p, q, r), x1hat, x2hat.

    x1'    = f1(x1) x2                          f1 = blockdiag(1, H(Omega))         (1), (5)
    x2'    = f2(x2) + Jbar u                    f2(x2) = (0, -J^-1 (w x J w))
    x1hat' = f1(x1) x2hat + L1 (x1 - x1hat)                                         (6)
    x2hat' = f2(x2hat) + Jbar u + L2 (x1 - x1hat)

Controller (MODEL.md section 5, the [decision] law whose Lyapunov derivative is (21)):

    e1       = x1 - xd,  Theta1 = diag(1/(kb1^2 - e1^2))  (quadratic law: I)
    alpha    = f1^-1 (-k1 e1 + xd') - (eps1/2) f1^T Theta1 e1                       (12)
    e2       = x2hat - alpha,  Theta3 = diag(1/(kb2^2 - e2^2))  (quadratic law: I)
    A        = (d alpha/d x1) f1
    alphadot = (d alpha/d x1) f1 x2hat + (d alpha/d xd) xd' + (d alpha/d xd') xd''
    tau_a    = -k2 e2 - (eps2/2) A A^T Theta3 e2                                    (20)
    Jbar u   = -f2(x2hat) - L2 (x1 - x1hat) + alphadot - Theta3^-1 f1^T Theta1 e1 + tau_a

Jbar u enters the plant directly, so u = (u1, tau) = (m (Jbar u)_0, J (Jbar u)_{1..3}).

The derivatives of alpha are symbolic (sympy jacobians of the expression above, lambdified);
`selftest` checks them against complex-step derivatives (a second exact route) and checks
f1^-1 symbolically.

Integration: scipy solve_ivp, DOP853 (or Radau) at rtol 1e-11, atol 1e-12 by default. Every
bound is an event function (kb1_i^2 - e1_i^2, kb2_i^2 - e2_i^2, pi/2 - |theta|,
cos(phi) cos(theta), and with lmi.lipschitz the rate box for x2 and x2hat), located by
solve_ivp's root finder on the dense output. Under the blf law the first failure ends the run
(Theta1, Theta3 are singular at the bound); under the quadratic law a bound or box crossing is
recorded (the first one is the failure) and the run goes on to the horizon; leaving the plant
domain always ends it. Maxima are taken over the solver's steps and the dense output on a
grid of 1e-5 s on [0, 1] and 1e-4 s after.

Usage:
    reference_closed_loop.py run PROBLEM [--law blf|quadratic] [--L1 a --L2 b | --gains F]
                             [--eps1 e --eps2 e] [--method DOP853|Radau] [--rtol] [--atol]
                             [--set path=json ...]
    reference_closed_loop.py selftest
    reference_closed_loop.py table [--out tests/data/reference_closed_loop.json]
`--set` edits the loaded problem (e.g. --set scenario.initial_state.0=5.5); `--gains F` reads
{"L1": [[...]], "L2": [[...]]} from a JSON file. Needs the Debian python (/usr/bin/python3).
"""
import argparse
import copy
import json
import math
import os
import sys
import time

import numpy as np
import scipy
import sympy as sp
from scipy.integrate import solve_ivp

E1_NAMES = ["h", "phi", "theta", "psi"]
E2_NAMES = ["v", "p", "q", "r"]
RATE_NAMES = ["p", "q", "r"]


# ---- symbolic virtual control and its exact derivatives -----------------------------------

def _H(phi, theta):
    return sp.Matrix([[1, sp.sin(phi) * sp.tan(theta), sp.cos(phi) * sp.tan(theta)],
                      [0, sp.cos(phi), -sp.sin(phi)],
                      [0, sp.sin(phi) / sp.cos(theta), sp.cos(phi) / sp.cos(theta)]])


def _H_inverse(phi, theta):
    # Omega' = H w inverted: w = H^-1 Omega' (checked symbolically in selftest).
    return sp.Matrix([[1, 0, -sp.sin(theta)],
                      [0, sp.cos(phi), sp.sin(phi) * sp.cos(theta)],
                      [0, -sp.sin(phi), sp.cos(phi) * sp.cos(theta)]])


def _blockdiag1(M3):
    M = sp.zeros(4, 4)
    M[0, 0] = 1
    M[1:, 1:] = M3
    return M


class AlphaFunctions:
    """alpha(x1, xd, xd') and its jacobians, for one law ('blf' or 'quadratic')."""

    def __init__(self, law):
        x1 = sp.Matrix(sp.symbols("h phi theta psi", real=True))
        xd = sp.Matrix(sp.symbols("xd0:4", real=True))
        xdp = sp.Matrix(sp.symbols("xdp0:4", real=True))
        k1, eps1 = sp.symbols("k1 eps1", positive=True)
        kb1 = sp.Matrix(sp.symbols("kb1_0:4", positive=True))
        f1 = _blockdiag1(_H(x1[1], x1[2]))
        f1inv = _blockdiag1(_H_inverse(x1[1], x1[2]))
        e1 = x1 - xd
        if law == "blf":
            Theta1 = sp.diag(*[1 / (kb1[i] ** 2 - e1[i] ** 2) for i in range(4)])
        else:
            Theta1 = sp.eye(4)
        alpha = f1inv * (-k1 * e1 + xdp) - (eps1 / 2) * f1.T * Theta1 * e1
        self.symbols = (x1, xd, xdp, k1, eps1, kb1)
        self.alpha_expr = alpha
        self.f1_expr, self.f1inv_expr = f1, f1inv
        args = list(x1) + list(xd) + list(xdp) + [k1, eps1] + list(kb1)
        exprs = [m.tolist() for m in
                 (alpha, alpha.jacobian(x1), alpha.jacobian(xd), alpha.jacobian(xdp))]
        self._f = sp.lambdify(args, exprs, modules="numpy", cse=True)
        self._alpha_only = sp.lambdify(args, alpha.tolist(), modules="numpy", cse=True)
        # The same expressions on Python floats: the right-hand side evaluates one state at a
        # time, where numpy's per-call overhead would dominate.
        self._f_scalar = sp.lambdify(args, exprs, modules="math", cse=True)
        self._alpha_scalar = sp.lambdify(args, alpha.tolist(), modules="math", cse=True)

    @staticmethod
    def _args(x1, xd, xdp, k1, eps1, kb1):
        return list(x1) + list(xd) + list(xdp) + [k1, eps1] + list(kb1)

    @staticmethod
    def _float_args(x1, xd, xdp, k1, eps1, kb1):
        return (x1.tolist() + xd.tolist() + xdp.tolist() + [float(k1), float(eps1)]
                + kb1.tolist())

    def __call__(self, x1, xd, xdp, k1, eps1, kb1):
        """x1, xd, xdp: arrays (4, N). Returns alpha (4, N) and jacobians (4, 4, N)."""
        N = x1.shape[1]
        out = self._f(*self._args(x1, xd, xdp, k1, eps1, kb1))
        return [_broadcast(o, N) for o in out]

    def scalar(self, x1, xd, xdp, k1, eps1, kb1):
        """One state: alpha (4,) and jacobians (4, 4) from 1-D float inputs."""
        out = self._f_scalar(*self._float_args(x1, xd, xdp, k1, eps1, kb1))
        arrays = [np.array(o, dtype=float) for o in out]
        arrays[0] = arrays[0][:, 0]
        return arrays

    def alpha_scalar(self, x1, xd, xdp, k1, eps1, kb1):
        out = self._alpha_scalar(*self._float_args(x1, xd, xdp, k1, eps1, kb1))
        return np.array(out, dtype=float)[:, 0]

    def alpha(self, x1, xd, xdp, k1, eps1, kb1):
        """alpha for complex or real 1-D inputs (4,)."""
        out = self._alpha_only(*self._args(x1, xd, xdp, k1, eps1, kb1))
        return np.array([complex(v[0]) if np.iscomplexobj(v[0]) else v[0] for v in out])


def _broadcast(nested, N):
    """A lambdified Matrix (nested lists whose constant entries are scalars) as an array
    (rows, cols, N), or (rows, N) for a column vector."""
    rows = [[np.broadcast_to(np.asarray(e, dtype=float), (N,)) for e in row] for row in nested]
    arr = np.array(rows)
    if arr.shape[1] == 1:
        return arr[:, 0, :]
    return arr


# ---- numeric pieces ---------------------------------------------------------------------

def f1_numeric(x1):
    """f1(x1) for x1 of shape (4, N): array (4, 4, N)."""
    phi, theta = x1[1], x1[2]
    N = x1.shape[1]
    z, o = np.zeros(N), np.ones(N)
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    return np.array([[o, z, z, z],
                     [z, o, sf * tt, cf * tt],
                     [z, z, cf, -sf],
                     [z, z, sf / ct, cf / ct]])


def f2_numeric(x2, J):
    """f2(x2) = (0, -J^-1 (w x J w)), x2 of shape (4, N)."""
    w = x2[1:]
    Jw = J[:, None] * w
    cross = np.cross(w.T, Jw.T).T
    return np.vstack([np.zeros((1, x2.shape[1])), -cross / J[:, None]])


def f1_scalar(x1):
    _, phi, theta, _ = x1.tolist()
    sf, cf, tt, ct = math.sin(phi), math.cos(phi), math.tan(theta), math.cos(theta)
    return np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, 1.0, sf * tt, cf * tt],
                     [0.0, 0.0, cf, -sf],
                     [0.0, 0.0, sf / ct, cf / ct]])


def f2_scalar(x2, J):
    """f2 at one state, the cross product written out: (w x Jw) = ((Jzz - Jyy) q r,
    (Jxx - Jzz) p r, (Jyy - Jxx) p q)."""
    _, p, q, r = x2.tolist()
    Jxx, Jyy, Jzz = J.tolist()
    return np.array([0.0, -(Jzz - Jyy) * q * r / Jxx, -(Jxx - Jzz) * p * r / Jyy,
                     -(Jyy - Jxx) * p * q / Jzz])


def mv(A, x):
    return np.einsum("ijn,jn->in", A, x)


def mm(A, B):
    return np.einsum("ijn,jkn->ikn", A, B)


def tr(A):
    return np.transpose(A, (1, 0, 2))


class Reference:
    def __init__(self, channels):
        self.offset = np.array([c.get("offset", 0.0) for c in channels], dtype=float)
        self.amp = np.array([c.get("amplitude", 0.0) for c in channels], dtype=float)
        self.freq = np.array([c.get("frequency", 0.0) for c in channels], dtype=float)
        self.phase = np.array([c.get("phase", 0.0) for c in channels], dtype=float)

    def __call__(self, t):
        """xd, xd', xd'' at times t (N,): arrays (4, N)."""
        arg = self.freq[:, None] * t[None, :] + self.phase[:, None]
        a, w = self.amp[:, None], self.freq[:, None]
        return (self.offset[:, None] + a * np.sin(arg), a * w * np.cos(arg),
                -a * w * w * np.sin(arg))


class ClosedLoop:
    def __init__(self, problem, law, L1, L2, eps1, eps2, alpha_functions):
        af = problem["airframe"]
        ctl = problem["controller"]
        sc = problem["scenario"]
        self.m = float(af["mass"])
        self.J = np.array(af["inertia"], dtype=float)
        self.law = law
        self.k1, self.k2 = float(ctl["k1"]), float(ctl["k2"])
        self.kb1 = np.array(ctl["kb1"], dtype=float)
        self.kb2 = np.array(ctl["kb2"], dtype=float)
        self.L1, self.L2 = np.array(L1, dtype=float), np.array(L2, dtype=float)
        self.eps1, self.eps2 = float(eps1), float(eps2)
        self.ref = Reference(sc.get("reference", [{}, {}, {}, {}]))
        self.alpha_fn = alpha_functions[law]
        self._e2_cache = (None, None)
        self.box = None
        lip = problem["lmi"].get("lipschitz")
        if lip is not None:
            self.box = np.array(lip["rates"], dtype=float)
            self.M1, self.M2 = 0.0, vertex_M2(self.J, self.box)
        else:
            self.M1, self.M2 = float(problem["lmi"]["M1"]), float(problem["lmi"]["M2"])

    def controller(self, t, Y):
        """Everything the law computes, for states Y (16, N) at times t (N,)."""
        x1, x2hat, x1hat = Y[0:4], Y[12:16], Y[8:12]
        xd, xdp, xdpp = self.ref(t)
        alpha, dadx1, dadxd, dadxdp = self.alpha_fn(x1, xd, xdp, self.k1, self.eps1, self.kb1)
        f1 = f1_numeric(x1)
        e1 = x1 - xd
        e2 = x2hat - alpha
        if self.law == "blf":
            theta1 = 1.0 / (self.kb1[:, None] ** 2 - e1 ** 2)
            theta3_inv = self.kb2[:, None] ** 2 - e2 ** 2
            theta3 = 1.0 / theta3_inv
        else:
            theta1 = np.ones_like(e1)
            theta3_inv = np.ones_like(e2)
            theta3 = theta3_inv
        A = mm(dadx1, f1)
        alphadot = mv(A, x2hat) + mv(dadxd, xdp) + mv(dadxdp, xdpp)
        tau_a = -self.k2 * e2 - 0.5 * self.eps2 * mv(mm(A, tr(A)), theta3 * e2)
        x1til = x1 - x1hat
        jbar_u = (-f2_numeric(x2hat, self.J) - self.L2 @ x1til + alphadot
                  - theta3_inv * mv(tr(f1), theta1 * e1) + tau_a)
        u = np.vstack([self.m * jbar_u[0:1], self.J[:, None] * jbar_u[1:]])
        return {"e1": e1, "e2": e2, "alpha": alpha, "jbar_u": jbar_u, "u": u, "f1": f1}

    def rhs(self, t, y):
        """The closed loop at one state: the same law as controller(), on 1-D arrays (a
        second code path for the same formulas; `selftest` checks that the two agree)."""
        x1, x2, x1hat, x2hat = y[0:4], y[4:8], y[8:12], y[12:16]
        xd, xdp, xdpp = (v[:, 0] for v in self.ref(np.array([t])))
        alpha, dadx1, dadxd, dadxdp = self.alpha_fn.scalar(x1, xd, xdp, self.k1, self.eps1,
                                                           self.kb1)
        f1 = f1_scalar(x1)
        e1 = x1 - xd
        e2 = x2hat - alpha
        if self.law == "blf":
            theta1 = 1.0 / (self.kb1 ** 2 - e1 ** 2)
            theta3_inv = self.kb2 ** 2 - e2 ** 2
        else:
            theta1 = np.ones(4)
            theta3_inv = np.ones(4)
        A = dadx1 @ f1
        alphadot = A @ x2hat + dadxd @ xdp + dadxdp @ xdpp
        tau_a = -self.k2 * e2 - 0.5 * self.eps2 * (A @ (A.T @ (e2 / theta3_inv)))
        x1til = x1 - x1hat
        f2hat = f2_scalar(x2hat, self.J)
        jbar_u = -f2hat - self.L2 @ x1til + alphadot - theta3_inv * (f1.T @ (theta1 * e1)) + tau_a
        d_x1 = f1 @ x2
        d_x2 = f2_scalar(x2, self.J) + jbar_u
        d_x1hat = f1 @ x2hat + self.L1 @ x1til
        d_x2hat = f2hat + jbar_u + self.L2 @ x1til
        return np.concatenate([d_x1, d_x2, d_x1hat, d_x2hat])

    def e2_scalar(self, t, y):
        xd, xdp, _ = (v[:, 0] for v in self.ref(np.array([t])))
        key = (t, y.tobytes())
        if self._e2_cache[0] != key:
            a = self.alpha_fn.alpha_scalar(y[0:4], xd, xdp, self.k1, self.eps1, self.kb1)
            self._e2_cache = (key, y[12:16] - a)
        return self._e2_cache[1]

    def initial_state(self, problem):
        sc = problem["scenario"]
        x0 = np.array(sc["initial_state"], dtype=float)
        init = sc.get("observer_init", "zero")
        x1 = x0[:4]
        if init == "zero":
            x1hat, x2hat = x1.copy(), np.zeros(4)
        elif init == "alpha":
            xd, xdp, _ = self.ref(np.array([0.0]))
            a = self.alpha_fn(x1[:, None], xd, xdp, self.k1, self.eps1, self.kb1)[0]
            x1hat, x2hat = x1.copy(), a[:, 0]
        else:
            x1hat = np.array(init["x1hat"], dtype=float)
            x2hat = np.array(init["x2hat"], dtype=float)
        return np.concatenate([x0, x1hat, x2hat])

    # Event functions: positive inside, zero on the bound.
    def events(self):
        evs, labels = [], []

        def make_e1(i):
            ref = self.ref

            def ev(t, y):
                xd = ref.offset[i] + ref.amp[i] * math.sin(ref.freq[i] * t + ref.phase[i])
                e = y[i] - xd
                return self.kb1[i] ** 2 - e * e
            return ev

        def make_e2(i):
            def ev(t, y):
                e = self.e2_scalar(t, y)[i]
                return self.kb2[i] ** 2 - e * e
            return ev

        for i in range(4):
            evs.append(make_e1(i))
            labels.append(("bound", E1_NAMES[i], "e1", i))
        for i in range(4):
            evs.append(make_e2(i))
            labels.append(("bound", E2_NAMES[i], "e2", i))
        evs.append(lambda t, y: math.pi / 2 - abs(y[2]))
        labels.append(("domain", "theta", "theta", 2))
        evs.append(lambda t, y: math.cos(y[1]) * math.cos(y[2]))
        labels.append(("domain", "phi", "cos(phi)cos(theta)", 1))
        if self.box is not None:
            def make_box(offset, i, what):
                def ev(t, y):
                    return self.box[i] ** 2 - y[offset + 1 + i] ** 2
                return ev
            for what, offset in (("x2", 4), ("x2hat", 12)):
                for i in range(3):
                    evs.append(make_box(offset, i, what))
                    labels.append(("box", RATE_NAMES[i], what, i))
        for ev, lab in zip(evs, labels):
            ev.direction = -1
            ev.terminal = (self.law == "blf") or lab[0] == "domain"
        return evs, labels


def vertex_M2(J, rates):
    """MODEL.md 4a: max over the 8 box vertices of sigma_max(D(v))^2."""
    Jxx, Jyy, Jzz = J
    a1, a2, a3 = (Jyy - Jzz) / Jxx, (Jzz - Jxx) / Jyy, (Jxx - Jyy) / Jzz
    best = 0.0
    for sp_ in (-1, 1):
        for sq in (-1, 1):
            for sr in (-1, 1):
                p, q, r = sp_ * rates[0], sq * rates[1], sr * rates[2]
                D = np.array([[0, a1 * r, a1 * q], [a2 * r, 0, a2 * p], [a3 * q, a3 * p, 0]])
                best = max(best, np.linalg.svd(D, compute_uv=False)[0] ** 2)
    return float(best)


# ---- a run --------------------------------------------------------------------------------

def failure_reason(kind, what, i, y, t, loop):
    if kind == "bound":
        if what == "e1":
            xd = loop.ref(np.array([t]))[0][i, 0]
            return "|e1| = %.6g reached kb1 = %.6g" % (abs(y[i] - xd), loop.kb1[i])
        return "|e2| reached kb2 = %.6g" % loop.kb2[i]
    if kind == "domain":
        if what == "theta":
            return "left the plant domain: |theta| reached pi/2"
        return "left the plant domain: cos(phi) cos(theta) reached 0"
    return "left the certified domain: |%s| of %s reached %.6g" % (RATE_NAMES[i], what,
                                                                   loop.box[i])


def sample_grid(t0, t1):
    fine_end = min(t1, 1.0)
    parts = [np.linspace(t0, fine_end, int(round((fine_end - t0) / 1e-5)) + 1)]
    if t1 > fine_end:
        parts.append(np.linspace(fine_end, t1, int(round((t1 - fine_end) / 1e-4)) + 1))
    return np.unique(np.concatenate(parts))


def run(problem, law=None, L1=None, L2=None, eps1=None, eps2=None, method="DOP853",
        rtol=1e-11, atol=1e-12, alpha_functions=None):
    law = law or problem["controller"].get("law", "blf")
    if alpha_functions is None:
        alpha_functions = {law: AlphaFunctions(law)}
    eps_list = problem["lmi"].get("epsilon", [1, 1, 1, 1, 1, 1])
    if eps1 is None:
        if not isinstance(eps_list, list) or not isinstance(eps_list[0], (int, float)):
            raise SystemExit("eps1 is free in the problem; pass --eps1")
        eps1 = eps_list[0]
    if eps2 is None:
        if not isinstance(eps_list, list) or not isinstance(eps_list[1], (int, float)):
            raise SystemExit("eps2 is free in the problem; pass --eps2")
        eps2 = eps_list[1]
    if L1 is None:
        L1, L2 = problem["gains"]["L1"], problem["gains"]["L2"]
    loop = ClosedLoop(problem, law, L1, L2, eps1, eps2, alpha_functions)
    y0 = loop.initial_state(problem)
    horizon = float(problem["scenario"].get("horizon", 20))
    evs, labels = loop.events()

    result = {"law": law, "integrator": {"method": method, "rtol": rtol, "atol": atol,
                                         "scipy": scipy.__version__}}
    # Assumption 1 and the domain at t = 0.
    for ev, lab in zip(evs, labels):
        if ev(0.0, y0) <= 0:
            result.update({"constraints_held": False, "t_end": 0.0, "failure": {
                "time": 0.0, "channel": lab[1],
                "reason": "at t = 0: " + failure_reason(lab[0], lab[2], lab[3], y0, 0.0,
                                                        loop)}})
            return result

    start = time.perf_counter()
    sol = solve_ivp(loop.rhs, (0.0, horizon), y0, method=method, rtol=rtol, atol=atol,
                    dense_output=True, events=evs)
    seconds = time.perf_counter() - start
    if sol.status < 0:
        raise RuntimeError("solve_ivp failed: %s" % sol.message)
    t_end = float(sol.t[-1])
    failure = None
    first = None
    for k, te in enumerate(sol.t_events):
        if len(te) and (first is None or te[0] < first[0]):
            first = (float(te[0]), k, sol.y_events[k][0])
    if first is not None:
        te, k, ye = first
        kind, channel, what, i = labels[k]
        failure = {"time": te, "channel": channel, "kind": kind,
                   "reason": failure_reason(kind, what, i, ye, te, loop)}

    ts = np.unique(np.concatenate([sample_grid(0.0, t_end), sol.t]))
    Y = sol.sol(ts)
    Y[:, -1] = sol.y[:, -1]
    c = loop.controller(ts, Y)
    x1, x2, x1hat, x2hat = Y[0:4], Y[4:8], Y[8:12], Y[12:16]
    x2til = x2 - x2hat
    F = f2_numeric(x2, loop.J) - f2_numeric(x2hat, loop.J)
    denom = loop.M1 * np.sum((x1 - x1hat) ** 2, axis=0) + loop.M2 * np.sum(x2til ** 2, axis=0)
    Fn = np.sum(F ** 2, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(denom > 0, Fn / denom, 0.0)
    result.update({
        "constraints_held": failure is None,
        "t_end": t_end,
        "failure": failure,
        "max_e1_ratio": (np.abs(c["e1"]).max(axis=1) / loop.kb1).tolist(),
        "max_e2_ratio": (np.abs(c["e2"]).max(axis=1) / loop.kb2).tolist(),
        "max_abs_u": np.abs(c["u"]).max(axis=1).tolist(),
        "final_abs_e1": np.abs(c["e1"][:, -1]).tolist(),
        "final_abs_x2til": np.abs(x2til[:, -1]).tolist(),
        "max_abs_rates_x2": np.abs(x2[1:]).max(axis=1).tolist(),
        "max_abs_rates_x2hat": np.abs(x2hat[1:]).max(axis=1).tolist(),
        "max_lipschitz_ratio": float(ratio.max()),
        "M1": loop.M1, "M2": loop.M2,
        "eps1": loop.eps1, "eps2": loop.eps2,
        "x2hat0": y0[12:16].tolist(),
        "steps": int(len(sol.t) - 1), "rhs_evaluations": int(sol.nfev),
        "samples": int(len(ts)), "seconds": seconds,
    })
    if loop.box is not None:
        result["box"] = loop.box.tolist()
    return result


# ---- self-test: derivatives by a second exact route -----------------------------------------

def selftest():
    phi, theta = sp.symbols("phi theta", real=True)
    diff = sp.simplify(_H(phi, theta) * _H_inverse(phi, theta) - sp.eye(3))
    assert diff == sp.zeros(3, 3), diff
    rng = np.random.default_rng(1)
    worst = 0.0
    for law in ("blf", "quadratic"):
        af = AlphaFunctions(law)
        for _ in range(20):
            kb1 = rng.uniform(0.5, 1.5, 4)
            x1 = rng.uniform(-0.6, 0.6, 4)
            xd = x1 - rng.uniform(-0.4, 0.4, 4)
            xdp = rng.uniform(-1, 1, 4)
            k1, eps1 = rng.uniform(0.5, 3), rng.uniform(0.5, 2)
            _, dx1, dxd, dxdp = af(x1[:, None], xd[:, None], xdp[:, None], k1, eps1, kb1)
            h = 1e-30
            for (J, which) in ((dx1, 0), (dxd, 1), (dxdp, 2)):
                for j in range(4):
                    args = [x1.astype(complex), xd.astype(complex), xdp.astype(complex)]
                    args[which][j] += 1j * h
                    col = np.imag(af.alpha(*args, k1, eps1, kb1)) / h
                    err = np.abs(col - J[:, j, 0]).max() / max(1.0, np.abs(col).max())
                    worst = max(worst, err)
    print(json.dumps({"H_times_H_inverse_is_I": True,
                      "max_rel_diff_symbolic_vs_complex_step": worst}))
    assert worst < 1e-12, worst
    # The scalar right-hand side and the vectorised controller used for the summaries are
    # two code paths for the same law: they must agree.
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    problem = load_problem(os.path.join(root, "problems", "paper-gains-replay.json"))
    path_gap = 0.0
    for law in ("blf", "quadratic"):
        loop = ClosedLoop(problem, law, problem["gains"]["L1"], problem["gains"]["L2"], 1.0,
                          1.0, {law: AlphaFunctions(law)})
        y0 = loop.initial_state(problem)
        for _ in range(10):
            y = y0 + rng.normal(0, 0.02, 16)
            t = rng.uniform(0, 20)
            c = loop.controller(np.array([t]), y[:, None])
            xdot = f2_numeric(y[4:8, None], loop.J)[:, 0] + c["jbar_u"][:, 0]
            path_gap = max(path_gap, np.abs(xdot - loop.rhs(t, y)[4:8]).max()
                           / max(1.0, np.abs(xdot).max()))
    print(json.dumps({"max_rel_diff_rhs_vs_vectorised_controller": path_gap}))
    assert path_gap < 1e-12, path_gap
    J = np.array([0.26, 0.35, 0.29])
    m2 = vertex_M2(J, [1, 1, 1])
    print(json.dumps({"M2_paper_airframe_unit_box": m2}))
    assert abs(m2 - 0.23798) < 1e-5


# ---- problem editing and the fixture table --------------------------------------------------

def set_path(problem, assignment):
    path, value = assignment.split("=", 1)
    keys = path.split(".")
    node = problem
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = json.loads(value)
    else:
        node[last] = json.loads(value)


def load_problem(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def scaled_identity(a):
    return (a * np.eye(4)).tolist()


def table_cases(root):
    base = load_problem(os.path.join(root, "problems", "paper-gains-replay.json"))
    cases = []
    cases.append(("paper_gains_replay_blf", "problems/paper-gains-replay.json as bundled",
                  copy.deepcopy(base), "blf",
                  "run problems/paper-gains-replay.json"))
    p = copy.deepcopy(base)
    p["controller"]["law"] = "quadratic"
    cases.append(("paper_gains_replay_quadratic", "the same with the quadratic law",
                  p, "quadratic", "run problems/paper-gains-replay.json --law quadratic"))
    p3 = copy.deepcopy(base)
    p3["scenario"]["initial_state"][0] = 5.5
    cases.append(("paper_h0_5.5_blf", "paper-gains-replay with h(0) = 5.5", p3, "blf",
                  "run problems/paper-gains-replay.json --set scenario.initial_state.0=5.5"))
    p4 = copy.deepcopy(p3)
    p4["airframe"]["mass"] = 10
    p4["airframe"]["inertia"] = [0.3, 0.4, 0.5]
    p4["gains"] = {"L1": scaled_identity(2.0), "L2": scaled_identity(3.0)}
    p4["controller"]["k1"] = 3
    p4["controller"]["k2"] = 2
    cases.append(("second_airframe_blf",
                  "m = 10, J = diag(0.3, 0.4, 0.5), L1 = 2 I, L2 = 3 I, k1 = 3, k2 = 2, "
                  "otherwise as paper_h0_5.5_blf", p4, "blf",
                  "run problems/paper-gains-replay.json --set scenario.initial_state.0=5.5 "
                  "--set airframe.mass=10 --set airframe.inertia=[0.3,0.4,0.5] --L1 2 --L2 3 "
                  "--set controller.k1=3 --set controller.k2=2"))
    return cases


def table(out, root):
    funcs = {"blf": AlphaFunctions("blf"), "quadratic": AlphaFunctions("quadratic")}
    entries = []
    for name, what, problem, law, cmd in table_cases(root):
        problem["name"] = name
        res = run(problem, law=law, alpha_functions=funcs)
        cross = run(problem, law=law, method="Radau", alpha_functions=funcs)
        res.pop("seconds")  # the fixture holds only what the inputs determine
        keys = ("max_e1_ratio", "max_e2_ratio", "max_abs_u", "max_abs_rates_x2",
                "max_abs_rates_x2hat")
        agree = max(abs(a - b) / max(1.0, abs(a)) for k in keys
                    for a, b in zip(res[k], cross[k]))
        if res["failure"] or cross["failure"]:
            agree = max(agree, abs(res["failure"]["time"] - cross["failure"]["time"]))
        entries.append({"name": name, "what": what,
                        "command": "/usr/bin/python3 scripts/reference_closed_loop.py " + cmd,
                        "problem": problem, "result": res,
                        "radau_max_rel_diff": agree})
        print("%s: held=%s failure=%s radau diff %.2e" % (name, res["constraints_held"],
                                                          res["failure"], agree),
              file=sys.stderr)
    doc = {
        "generator": "/usr/bin/python3 scripts/reference_closed_loop.py table",
        "python": sys.version.split()[0], "scipy": scipy.__version__,
        "numpy": np.__version__, "sympy": sp.__version__,
        "integration": "solve_ivp DOP853, rtol 1e-11, atol 1e-12, dense output; bounds and "
                       "domain located as events; maxima over the steps and the dense output "
                       "every 1e-5 s on [0, 1] and 1e-4 s after",
        "cross_check": "each case rerun with Radau at the same tolerances; "
                       "radau_max_rel_diff is the largest relative difference of the peak "
                       "values (and the absolute difference of the failure time)",
        "semantics": "max_* over [0, t_end]; under blf the first failure ends the run, under "
                     "quadratic the first bound crossing is the failure and the run continues "
                     "to the horizon; u = (u1, tau_x, tau_y, tau_z), "
                     "u1 = cos(phi)cos(theta)Tm - m g",
        "cases": entries,
    }
    with open(out, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("problem")
    r.add_argument("--law", choices=["blf", "quadratic"])
    r.add_argument("--L1", type=float)
    r.add_argument("--L2", type=float)
    r.add_argument("--gains")
    r.add_argument("--eps1", type=float)
    r.add_argument("--eps2", type=float)
    r.add_argument("--method", default="DOP853", choices=["DOP853", "Radau", "LSODA", "BDF"])
    r.add_argument("--rtol", type=float, default=1e-11)
    r.add_argument("--atol", type=float, default=1e-12)
    r.add_argument("--set", action="append", default=[])
    sub.add_parser("selftest")
    t = sub.add_parser("table")
    t.add_argument("--out", default="tests/data/reference_closed_loop.json")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if a.cmd == "selftest":
        selftest()
    elif a.cmd == "table":
        table(a.out, root)
    else:
        problem = load_problem(a.problem)
        for s in a.set:
            set_path(problem, s)
        L1 = L2 = None
        if a.gains:
            g = load_problem(a.gains)
            L1, L2 = g["L1"], g["L2"]
        elif a.L1 is not None or a.L2 is not None:
            if a.L1 is None or a.L2 is None:
                raise SystemExit("--L1 and --L2 go together")
            L1, L2 = scaled_identity(a.L1), scaled_identity(a.L2)
        res = run(problem, law=a.law, L1=L1, L2=L2, eps1=a.eps1, eps2=a.eps2,
                  method=a.method, rtol=a.rtol, atol=a.atol)
        print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
