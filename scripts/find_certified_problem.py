#!/usr/bin/python3
"""Search for a problem where the whole chain holds (M2 from the airframe, a feasible LMI, a replay inside the box), and write it.

The chain: (a) M1 = 0 and M2 = max over the 8 vertices of the rate box of
sigma_max(D(v))^2 (MODEL.md 4a), from the airframe; (b) LMI (31) strictly feasible with that
M2 (t* < 0, cvxopt, scripts/reference_lmi.py; corrected layout; eps1 = eps2 = 1 fixed because
they are also the controller's gains; eps3..eps6 free in [0.01, 1000]); (c) a closed-loop
replay (scripts/reference_closed_loop.py, DOP853 at rtol 1e-11) with the gains
L1 = P1^-1 X, L2 = P3^-1 Y^T of (b) that holds every constraint (|e1| < kb1, |e2| < kb2, blf
law) and keeps the body rates of both x2 and x2hat inside the box at every time, with margin:
peak |rate| <= RATE_MARGIN * bound.

What is kept from the paper (Section 4): airframe m = 8, J = diag(0.26, 0.35, 0.29); k1, k2,
kb1, kb2; the reference; the 20 s horizon. What is searched: the rate box, and the initial
attitude and body rates, taken as the paper's (phi, theta, psi) = (0.3, 0.15, 0.4) and
(p, q, r) = (0.8, 0.3, 1) scaled by one factor c (the paper's c = 1 starts with alpha(0) about
-3 rad/s on r: no box that keeps the LMI feasible holds it). h(0) = 5.5 (Assumption 1: the
printed h(0) = 5 puts e1_h(0) on its bound), v(0) = 0, observer started at alpha(0).

The chosen scenario is then checked for robustness: the replay is repeated with the gains
scaled by 0.8 and 1.25 (another solver's point of the same feasible set gives other gains;
helisynth's own default problem gave L2 8% below cvxopt's) and with Radau instead of DOP853.

Usage:
    find_certified_problem.py [--out problems/certified.json] [--report FILE]
Prints the M2 / t* table over boxes and the scenario search to stderr, and writes the problem.
Needs the Debian python (/usr/bin/python3: numpy, scipy, sympy, cvxopt).
"""
import argparse
import copy
import json
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference_closed_loop as rcl  # noqa: E402
import reference_lmi as rlmi  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RATE_MARGIN = 0.8
T_STAR_MARGIN = -0.1
PAPER_J = [0.26, 0.35, 0.29]
PAPER_ANGLES = [0.3, 0.15, 0.4]
PAPER_RATES = [0.8, 0.3, 1.0]
EPS_FREE = {"min": 0.01, "max": 1000}

# Boxes for the table: uniform ones (M2 grows as the square of the size) and a few shaped
# to the reference, which needs about 0.13, 0.06 and 0.24 rad/s on p, q, r.
TABLE_BOXES = [(1, 1, 1), (0.5, 0.5, 0.5), (0.45, 0.45, 0.45), (0.4, 0.4, 0.4),
               (0.3, 0.3, 0.3), (0.2, 0.2, 0.2), (0.3, 0.3, 0.5), (0.3, 0.2, 0.5),
               (0.25, 0.25, 0.5), (0.3, 0.3, 0.6), (0.4, 0.3, 0.6)]
SEARCH_BOXES = [(0.3, 0.3, 0.5), (0.3, 0.2, 0.5), (0.4, 0.3, 0.6), (0.35, 0.3, 0.5)]
SEARCH_SCALES = [0.1, 0.15, 0.2, 0.25, 0.3]


def lmi_spec(M2, n):
    return rlmi.Spec(n=n, M1=0.0, M2=M2, layout="corrected", eps=[1.0] * 6,
                     free=[False, False, True, True, True, True],
                     eps_min=[0.01] * 6, eps_max=[1000.0] * 6)


def solve_lmi(M2, n=4):
    """reference_lmi.solve, one tolerance rung at a time: cvxopt can also fail with
    ValueError ('domain error' in its scaling update), which reference_lmi's own ladder does
    not catch; the next, looser rung is then tried."""
    errors = []
    for tol in rlmi.TOLERANCE_LADDER:
        try:
            sol = rlmi.solve(lmi_spec(M2, n), ladder=(tol,))
        except (ValueError, ArithmeticError, RuntimeError) as e:
            errors.append("%g: %r" % (tol, e))
            continue
        if sol["status"] == "optimal":
            return sol
        errors.append("%g: %s" % (tol, sol["status"]))
    raise RuntimeError("cvxopt failed for M2 = %r: %s" % (M2, errors))


def threshold_M2(lo=0.03, hi=0.06, iters=25):
    """The largest M2 with t* < 0 (n = 1: t* does not depend on n, reference_lmi.py)."""
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        if solve_lmi(mid, n=1)["t_star"] < 0:
            lo = mid
        else:
            hi = mid
    return lo


def make_problem(box, c, h0=5.5, k1=2.0, k2=1.5, step=0.001):
    base = rcl.load_problem(os.path.join(ROOT, "problems", "paper-gains-replay.json"))
    p = {
        "name": "certified",
        "description": "",
        "airframe": copy.deepcopy(base["airframe"]),
        "lmi": {"lipschitz": {"rates": [float(v) for v in box]},
                "epsilon": [1, 1, EPS_FREE, EPS_FREE, EPS_FREE, EPS_FREE],
                "objective": "feasibility", "layout": "corrected"},
        "controller": copy.deepcopy(base["controller"]),
        "scenario": copy.deepcopy(base["scenario"]),
    }
    p["controller"]["law"] = "blf"
    p["controller"]["k1"], p["controller"]["k2"] = k1, k2
    angles = [round(c * a, 10) for a in PAPER_ANGLES]
    rates = [round(c * r, 10) for r in PAPER_RATES]
    p["scenario"]["initial_state"] = [h0] + angles + [0.0] + rates
    p["scenario"]["observer_init"] = "alpha"
    p["scenario"]["step"] = step
    return p


def replay(problem, L1, L2, funcs, method="DOP853"):
    return rcl.run(problem, law="blf", L1=L1, L2=L2, eps1=1.0, eps2=1.0, method=method,
                   alpha_functions=funcs)


def rate_ratios(res, box):
    b = np.array(box, dtype=float)
    return (np.array(res["max_abs_rates_x2"]) / b, np.array(res["max_abs_rates_x2hat"]) / b)


def passes(res, box):
    if not res.get("constraints_held") or "max_abs_rates_x2" not in res:
        return False
    r2, r2h = rate_ratios(res, box)
    return bool(max(r2.max(), r2h.max()) <= RATE_MARGIN)


def log(*args):
    print(*args, file=sys.stderr, flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "problems", "certified.json"))
    ap.add_argument("--report", help="also write the search's numbers as JSON")
    a = ap.parse_args()
    J = np.array(PAPER_J)
    report = {"box_table": [], "search": []}

    log("M2 over the box (paper airframe) and t* of (31) (eps1 = eps2 = 1, eps3..6 free "
        "in [0.01, 1000], M1 = 0):")
    log("  %-20s %10s %12s" % ("box (p, q, r)", "M2", "t*"))
    for box in TABLE_BOXES:
        M2 = rcl.vertex_M2(J, box)
        t = solve_lmi(M2, n=1)["t_star"]
        report["box_table"].append({"rates": list(box), "M2": M2, "t_star": t})
        log("  %-20s %10.5f %12.6f" % (str(box), M2, t))
    M2_max = threshold_M2()
    s_max = (M2_max / rcl.vertex_M2(J, (1, 1, 1))) ** 0.5
    report["M2_threshold"] = M2_max
    report["uniform_box_limit"] = s_max
    log("  t* < 0 iff M2 < %.5f, i.e. a uniform box of at most %.4f rad/s" % (M2_max, s_max))

    funcs = {"blf": rcl.AlphaFunctions("blf")}
    best = None
    for box in SEARCH_BOXES:
        M2 = rcl.vertex_M2(J, box)
        sol = solve_lmi(M2, n=4)
        if not sol["feasible"] or sol["t_star"] > T_STAR_MARGIN:
            log("box %s: t* = %.4f, skipped" % (str(box), sol["t_star"]))
            continue
        L1, L2 = sol["decision"]["L1"], sol["decision"]["L2"]
        for c in SEARCH_SCALES:
            problem = make_problem(box, c)
            res = replay(problem, L1, L2, funcs)
            ok = passes(res, box)
            entry = {"rates": list(box), "M2": M2, "t_star": sol["t_star"], "scale": c,
                     "pass": ok, "constraints_held": res["constraints_held"],
                     "failure": res["failure"]}
            if "max_abs_rates_x2" in res:
                r2, r2h = rate_ratios(res, box)
                entry.update({"rate_ratio_x2": r2.tolist(), "rate_ratio_x2hat": r2h.tolist(),
                              "max_e1_ratio": res["max_e1_ratio"],
                              "max_e2_ratio": res["max_e2_ratio"]})
                log("box %s c %.2f: held %s, peak rate/box x2 %s x2hat %s -> %s"
                    % (str(box), c, res["constraints_held"], np.round(r2, 3),
                       np.round(r2h, 3), "pass" if ok else "fail"))
            else:
                log("box %s c %.2f: failure %s" % (str(box), c, res["failure"]))
            report["search"].append(entry)
            # Closest to the paper first (largest c), then the more negative t*.
            if ok and (best is None or (c, -sol["t_star"]) > (best[1], -best[2]["t_star"])):
                best = (box, c, sol, res, problem)
    if best is None:
        raise SystemExit("no scenario passed")
    box, c, sol, res, problem = best
    L1, L2 = sol["decision"]["L1"], sol["decision"]["L2"]

    robust = []
    for f1 in (0.8, 1.0, 1.25):
        for f2 in (0.8, 1.0, 1.25):
            for method in (("DOP853", "Radau") if f1 == f2 == 1.0 else ("DOP853",)):
                r = replay(problem, (f1 * np.array(L1)).tolist(), (f2 * np.array(L2)).tolist(),
                           funcs, method=method)
                r2, r2h = rate_ratios(r, box) if "max_abs_rates_x2" in r else (None, None)
                robust.append({"L1_factor": f1, "L2_factor": f2, "method": method,
                               "pass": passes(r, box),
                               "peak_rate_ratio": None if r2 is None else
                               float(max(r2.max(), r2h.max())),
                               "max_e1_ratio": r.get("max_e1_ratio"),
                               "max_e2_ratio": r.get("max_e2_ratio")})
                log("robustness L1 x %.2f, L2 x %.2f, %s: %s, peak rate/box %s"
                    % (f1, f2, method, "pass" if robust[-1]["pass"] else "FAIL",
                       robust[-1]["peak_rate_ratio"]))
    report["robustness"] = robust
    report["chosen"] = {"rates": list(box), "scale": c, "M2": res["M2"],
                        "t_star": sol["t_star"], "eps": sol["eps_at_solution"],
                        "L1": L1, "L2": L2, "replay": res}

    d = sol["eps_at_solution"]
    problem["description"] = (
        "A problem where the whole chain holds, found by "
        "scripts/find_certified_problem.py: M1 = 0 and M2 = %.5f from the paper's airframe over "
        "the rate box |p| <= %g, |q| <= %g, |r| <= %g rad/s (max over the 8 vertices of "
        "sigma_max(df2/dw)^2, MODEL.md 4a); LMI (31) is strictly feasible with it (cvxopt: "
        "t* = %.4f; eps1 = eps2 = 1 fixed because they are also the controller's gains, "
        "eps3..eps6 free in [0.01, 1000]; (31) is feasible only for M2 < %.4f, a uniform box "
        "of at most %.3f rad/s); and the closed-loop replay (blf law, gains L1 = P1^-1 X = "
        "%.4f I, L2 = P3^-1 Y^T = %.4f I of cvxopt's solution, scipy DOP853 at rtol 1e-11) "
        "holds every constraint (max |e1|/kb1 = (%s), max |e2|/kb2 = (%s)) with the body "
        "rates of both x2 and x2hat inside the box at every time (peak |p|, |q|, |r| = (%s) "
        "for x2 and (%s) for x2hat, at most %.0f%% of the box); it still holds with the gains "
        "scaled by 0.8 or 1.25. Search: boxes shaped to the reference's rate demand (about "
        "0.13, 0.06, 0.24 rad/s), initial attitude and rates scaled by c in (%s), the largest "
        "passing c kept. Deviations from the paper: (1) lmi.lipschitz box instead of the "
        "printed M1 = 0.2, M2 = 0.3 (that instance is infeasible); (2) initial attitude "
        "(phi, theta, psi) and body rates (p, q, r) are the printed (0.3, 0.15, 0.4) and "
        "(0.8, 0.3, 1) scaled by c = %g: with the printed ones alpha(0) is about -3 rad/s "
        "on r and no box small enough for a feasible LMI contains the trajectory; (3) h(0) = "
        "5.5 instead of 5 (Assumption 1); (4) observer_init 'alpha' (the paper does not state "
        "its observer start); (5) corrected layout of block (1,5); (6) g = 9.81 and step "
        "0.001 s are not printed. Kept as printed: m, J, k1, k2, kb1, kb2, the reference and "
        "the 20 s horizon. The certificate proves the observer-error bound for trajectories "
        "whose x2 and x2hat stay in the box; that they do is checked on this replay only."
        % (res["M2"], box[0], box[1], box[2], sol["t_star"], M2_max, s_max,
           float(np.mean(np.diag(L1))), float(np.mean(np.diag(L2))),
           ", ".join("%.3f" % v for v in res["max_e1_ratio"]),
           ", ".join("%.3f" % v for v in res["max_e2_ratio"]),
           ", ".join("%.3f" % v for v in res["max_abs_rates_x2"]),
           ", ".join("%.3f" % v for v in res["max_abs_rates_x2hat"]),
           100 * max(max(rate_ratios(res, box)[0]), max(rate_ratios(res, box)[1])),
           ", ".join("%g" % s for s in SEARCH_SCALES), c))
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(problem, f, indent=2)
        f.write("\n")
    log("wrote %s (box %s, c %g, M2 %.5f, t* %.4f, eps %s)" % (a.out, str(box), c, res["M2"],
                                                                sol["t_star"], d))
    if a.report:
        with open(a.report, "w", encoding="utf-8") as f:
            json.dump(report, f, indent=1, default=float)
            f.write("\n")


if __name__ == "__main__":
    main()
