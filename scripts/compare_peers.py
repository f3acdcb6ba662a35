#!/usr/bin/python3
"""Second opinion on t* of LMI (31): helisynth against CVXOPT, CSDP and SDPA.

For each case (the bundled problems and a generated set), solves feasp's program
    minimise t  s.t.  relaxed blocks <= t I, eps bounds hard
with
  * helisynth    `helisynth synth P --json` (its own LMI builder and barrier solver);
  * CVXOPT       the LMI built independently in Python by scripts/reference_lmi.py
                 (cvxopt.solvers.sdp, its tolerance ladder);
  * CSDP, SDPA   Debian's `csdp` (perturbobj=0, otherwise its defaults) and `sdpa` (defaults,
                 one thread) on `helisynth export P --format sdpa --no-radius`
                 (the radius R = 1e9 is inactive at every optimum here, and reference_lmi.py
                 solves without it too).
Prints t* of each, the largest disagreement with helisynth over the solvers that report
success, and median time ratios. Times: helisynth's in-process solve ("seconds" of --json) and
its whole process; CVXOPT's solvers.sdp call only (not the Python LMI build); CSDP and SDPA as
processes (their solve dominates). Cases are solved in turn, so all solvers see the same load.

The generated set (seeded): random airframe inertias, M2 from the airframe over a random rate
box (MODEL.md section 4a: the largest sigma_max(D(v))^2 over the box's vertices), rate box
log-uniform in [0.02, 2] rad/s (a tenth of that in every other case), M1 log-uniform in
[1e-3, 0.3] (in [1e-3, 1e-2] in every other case) (the rate-box derivation gives
M1 = 0, which the problem schema rejects; a positive M1 tests the M1 terms), eps fixed or free,
layouts, n = 1..8. M2 >= 1/4 is infeasible for every eps (reference_lmi.py), smaller M2 may be
either.

--paper-ratio K: instead, solve problems/aerospace2023.json K times alternately with helisynth
(in-process solve time) and cvxopt (solvers.sdp time) and print both medians and their ratio,
plus the whole helisynth process against the whole `reference_lmi.py solve` process, and CPU
times (helisynth's whole process, from getrusage of the children, against cvxopt's
solvers.sdp CPU time), which the machine's load distorts less than wall times. The synth
solve is the first in a fresh process (cold caches, lazy binding) while cvxopt's is repeated
in this one, so with build/bench/bench_synth present each run also times helisynth's solve
repeated in one process (`BM_SynthPaperProblem`): `warm_solve_ratio` compares like with like.

--scaling K: the paper's LMI at n = 1 ... 16 channels, helisynth (reduced and --no-reduce)
against cvxopt, K alternating runs for n <= 6 and one above (cvxopt takes minutes at n = 16);
with build/bench/bench_synth also helisynth's warm solves (`BM_PrintedReduced/n`,
`BM_PrintedFull/n`) in the same loop.

--polytopic-timing K: issue 15's benchmark, problems/polytopic-0.5.json (64 vertex blocks of
32 x 32), K alternating runs (default 5), medians of: helisynth synth (whole process, and its
"seconds"; skipped with the error when the tool does not accept the file yet); CVXOPT as the
whole process `reference_lmi.py solve-problem FILE --route cvxopt` (Python start, LMI build
and solvers.sdp) and its solvers.sdp call alone (the route's "seconds"); CSDP as the whole
`csdp` process on the SDPA-sparse file written beforehand (untimed) by `reference_lmi.py sdpa`,
and on `helisynth export --format sdpa --no-radius` when the tool exports the form. t* of each.

--replay-timing K: issue 16's replay benchmark against scipy solve_ivp, K alternating runs
(scripts/peer_replay.py says what is timed; needs build/bench/bench_replay).

Usage: compare_peers.py [--helisynth build/helisynth] [--cases N] [--seed S] [--json]
                        [--paper-ratio K] [--scaling K [--scaling-n N ...]]
                        [--polytopic-timing K [--polytopic-problem FILE]] [--replay-timing K]
Needs the Debian python (numpy, cvxopt) and the packages coinor-csdp, sdpa.
"""
import argparse
import itertools
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference_lmi as ref  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def m2_from_airframe(inertia, rates):
    """MODEL.md 4a: M2 = max over the vertices v of the rate box of sigma_max(D(v))^2."""
    Jxx, Jyy, Jzz = inertia
    a1, a2, a3 = (Jyy - Jzz) / Jxx, (Jzz - Jxx) / Jyy, (Jxx - Jyy) / Jzz
    best = 0.0
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        p, q, r = (s * w for s, w in zip(signs, rates))
        D = np.array([[0, a1 * r, a1 * q], [a2 * r, 0, a2 * p], [a3 * q, a3 * p, 0]])
        best = max(best, float(np.linalg.svd(D, compute_uv=False)[0] ** 2))
    return best


def spec_to_problem(name, spec, inertia=(0.26, 0.35, 0.29)):
    eps = []
    for i in range(6):
        eps.append({"min": spec.eps_min[i], "max": spec.eps_max[i]} if spec.free[i] else spec.eps[i])
    return {"name": name, "airframe": {"mass": 8, "gravity": 9.81, "inertia": list(inertia)},
            "lmi": {"M1": spec.M1, "M2": spec.M2, "epsilon": eps, "channels": spec.n,
                    "layout": spec.layout}}


def problem_to_spec(doc):
    lmi = doc["lmi"]
    spec = ref.Spec(n=lmi.get("channels", 4), M1=lmi["M1"], M2=lmi["M2"],
                    layout=lmi.get("layout", "corrected"))
    eps = lmi["epsilon"]
    if isinstance(eps, dict):
        eps = [eps] * 6
    for i, e in enumerate(eps):
        if isinstance(e, dict):
            spec.free[i] = True
            spec.eps_min[i], spec.eps_max[i] = e["min"], e["max"]
        else:
            spec.eps[i] = e
    return spec


def generated_cases(count, seed):
    rng = np.random.default_rng(seed)
    cases = []
    for k in range(count):
        inertia = tuple(float(v) for v in rng.uniform(0.1, 1.0, 3))
        rates = tuple(float(v) for v in 10 ** rng.uniform(-1.7, 0.3, 3))
        n = int(rng.integers(1, 9))
        # Every other case with small bounds, where (31) can be feasible.
        small = k % 2 == 1
        if small:
            rates = tuple(r / 10 for r in rates)
        spec = ref.Spec(n=n, M1=float(10 ** rng.uniform(-3, -2 if small else -0.5)),
                        M2=m2_from_airframe(inertia, rates),
                        layout=str(rng.choice(["corrected", "as-printed"])))
        mode = k % 3
        if mode == 0:      # all eps fixed
            spec.eps = [float(v) for v in 10 ** rng.uniform(-1, 1, 6)]
        elif mode == 1:    # all free
            ref.all_free(spec)
        else:              # eps1, eps2 fixed (controller gains), the rest free
            spec.eps = [1.0] * 6
            ref.all_free(spec, which=(3, 4, 5, 6))
        name = "gen%02d_n%d_M2_%.3g_%s" % (k, n, spec.M2, ("fixed", "free", "free3456")[mode])
        cases.append((name, spec_to_problem(name, spec, inertia)))
    return cases


def bundled_cases():
    out = []
    for f in ("aerospace2023.json", "default.json"):
        with open(os.path.join(ROOT, "problems", f)) as fh:
            doc = json.load(fh)
        out.append((f[:-5], doc))
    return out


def run(cmd, cwd=None):
    start = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    return p, time.perf_counter() - start


def solve_helisynth(exe, path, tmp, extra=()):
    p, wall = run([exe, "synth", path, "--json", "-q", "--no-replay", "-o", os.path.join(tmp, "c.json"), *extra])
    if p.returncode not in (0, 1):
        return {"ok": False, "error": (p.stderr or p.stdout).strip()[-200:], "process": wall}
    s = json.loads(p.stdout)
    return {"ok": True, "t": s["t"], "status": s["status"], "solve": s["seconds"], "process": wall}


def warm_helisynth_solve(bench):
    """Median seconds of `BM_SynthPaperProblem` (build_lmi + solve_lmi of the bundled paper
    problem, repeated in one process): helisynth's solve with warm caches, the way the
    cvxopt solve is timed (its import and first call are outside the loop)."""
    p, _ = run([bench, "--benchmark_filter=^BM_SynthPaperProblem$", "--benchmark_min_time=0.2",
                "--benchmark_format=json"])
    rows = json.loads(p.stdout)["benchmarks"]
    unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[rows[0]["time_unit"]]
    return rows[0]["real_time"] * unit


def warm_scaling_solves(bench, n):
    """Median seconds of `BM_PrintedReduced/n` and `BM_PrintedFull/n` (the paper's LMI at n
    channels, solved repeatedly in one process), or (None, None) without the bench binary."""
    if not os.path.exists(bench):
        return None, None
    p, _ = run([bench, "--benchmark_filter=^BM_Printed(Reduced|Full)/%d$" % n, "--benchmark_min_time=0.1",
                "--benchmark_format=json"])
    unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    got = {row["name"].split("/")[0]: row["real_time"] * unit[row["time_unit"]]
           for row in json.loads(p.stdout)["benchmarks"]}
    return got.get("BM_PrintedReduced"), got.get("BM_PrintedFull")


def solve_cvxopt(spec):
    timer = {"solve": 0.0, "solve_cpu": 0.0}
    inner = ref.solvers.sdp

    def timed(*a, **k):
        start, start_cpu = time.perf_counter(), time.process_time()
        try:
            return inner(*a, **k)
        finally:
            timer["solve"] += time.perf_counter() - start
            timer["solve_cpu"] += time.process_time() - start_cpu

    ref.solvers.sdp = timed
    try:
        r = ref.solve(spec)
    except Exception as e:  # a peer's failure is reported, not fatal
        return {"ok": False, "error": repr(e)[:200]}
    finally:
        ref.solvers.sdp = inner
    return {"ok": r["status"] == "optimal", "t": r["t_star"], "status": r["status"], "solve": timer["solve"],
            "solve_cpu": timer["solve_cpu"]}


def solve_csdp(datfile, tmp):
    sol = os.path.join(tmp, "csdp.sol")
    if os.path.exists(sol):
        os.remove(sol)
    # CSDP reads ./param.csdp. By default it perturbs the objective (perturbobj=1) for
    # robustness, which moves t* by up to ~1e-6 on these problems; solve the program as given.
    with open(os.path.join(tmp, "param.csdp"), "w") as fh:
        fh.write("perturbobj=0\n")
    p, wall = run(["csdp", datfile, sol], cwd=tmp)
    if not os.path.exists(sol):
        return {"ok": False, "error": p.stdout.strip()[-200:], "process": wall}
    # The solution file's first line is y = (x, t) in full precision (the log prints 8 digits).
    with open(sol) as fh:
        y = [float(v) for v in fh.readline().split()]
    # Return code 0: success (solution to full accuracy); others are partial successes or failures.
    return {"ok": p.returncode == 0, "t": y[-1], "code": p.returncode, "process": wall}


def solve_sdpa(datfile, tmp):
    out = os.path.join(tmp, "sdpa.out")
    if os.path.exists(out):
        os.remove(out)
    p, wall = run(["sdpa", "-ds", datfile, "-o", out, "-numThreads", "1"])
    text = open(out).read() if os.path.exists(out) else p.stdout
    m = re.search(r"objValPrimal\s*=\s*(\S+)", text)
    phase = re.search(r"phase\.value\s*=\s*(\S+)", text)
    if not m:
        return {"ok": False, "error": text.strip()[-200:], "process": wall}
    ph = phase.group(1) if phase else "?"
    return {"ok": ph == "pdOPT", "t": float(m.group(1)), "phase": ph, "process": wall}


def paper_ratio(args):
    path = os.path.join(ROOT, "problems", "aerospace2023.json")
    with open(path) as fh:
        spec = problem_to_spec(json.load(fh))
    h_solve, c_solve, h_proc, c_proc, h_cpu, c_cpu, w_solve = [], [], [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.paper_ratio):
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            h = solve_helisynth(args.helisynth, path, tmp)
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            h_cpu.append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
            c = solve_cvxopt(spec)
            c_cpu.append(c["solve_cpu"])
            _, c_wall = run([sys.executable, os.path.join(ROOT, "scripts", "reference_lmi.py"), "solve",
                             "--n", "4", "--M1", "0.2", "--M2", "0.3"])
            if os.path.exists(args.bench):
                w_solve.append(warm_helisynth_solve(args.bench))
            h_solve.append(h["solve"])
            h_proc.append(h["process"])
            c_solve.append(c["solve"])
            c_proc.append(c_wall)
    med = statistics.median
    out = {"runs": args.paper_ratio,
           "helisynth_solve_ms": 1e3 * med(h_solve), "cvxopt_solve_ms": 1e3 * med(c_solve),
           "solve_ratio": med(c_solve) / med(h_solve),
           "helisynth_process_ms": 1e3 * med(h_proc), "python_process_ms": 1e3 * med(c_proc),
           "process_ratio": med(c_proc) / med(h_proc),
           "helisynth_process_cpu_ms": 1e3 * med(h_cpu), "cvxopt_solve_cpu_ms": 1e3 * med(c_cpu),
           "cpu_ratio_cvxopt_solve_over_helisynth_process": med(c_cpu) / med(h_cpu)}
    if w_solve:  # both warm: helisynth's solve repeated in one process, as cvxopt's is
        out["helisynth_warm_solve_ms"] = 1e3 * med(w_solve)
        out["warm_solve_ratio"] = med(c_solve) / med(w_solve)
    print(json.dumps(out, indent=1))
    return 0


def scaling(args):
    """The paper's LMI at n channels: helisynth (reduced, the default, and --no-reduce up to
    n = 16) against cvxopt.solvers.sdp on the same LMI, runs alternating, medians."""
    with open(os.path.join(ROOT, "problems", "aerospace2023.json")) as fh:
        base = json.load(fh)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.scaling_n:
            doc = json.loads(json.dumps(base))
            doc["lmi"]["channels"] = n
            doc.pop("controller", None)  # n != 4 is an observer-only problem
            doc.pop("scenario", None)
            doc.pop("gains", None)
            path = os.path.join(tmp, "p%d.json" % n)
            with open(path, "w") as fh:
                json.dump(doc, fh)
            runs = args.scaling if n <= 6 else 1  # cvxopt needs seconds to minutes above n = 6
            h, hf, c, t, w, wf = [], [], [], {}, [], []
            for _ in range(runs):
                r = solve_helisynth(args.helisynth, path, tmp)
                rf = solve_helisynth(args.helisynth, path, tmp, ("--no-reduce",))
                warm, warm_full = warm_scaling_solves(args.bench, n)
                if warm is not None and warm_full is not None:
                    w.append(warm)
                    wf.append(warm_full)
                q = solve_cvxopt(problem_to_spec(doc))
                h.append(r["solve"])
                hf.append(rf["solve"])
                c.append(q["solve"])
                t = {"helisynth": r.get("t"), "helisynth_full": rf.get("t"), "cvxopt": q.get("t")}
            med = statistics.median
            row = {"n": n, "runs": runs, "helisynth_ms": 1e3 * med(h), "helisynth_full_ms": 1e3 * med(hf),
                   "cvxopt_ms": 1e3 * med(c), "ratio": med(c) / med(h), "ratio_full": med(c) / med(hf), "t": t}
            warm_text = ""
            if w:  # both warm: helisynth's solve repeated in one process, as cvxopt's is
                row.update({"helisynth_warm_ms": 1e3 * med(w), "helisynth_full_warm_ms": 1e3 * med(wf),
                            "warm_ratio": med(c) / med(w), "warm_ratio_full": med(c) / med(wf)})
                warm_text = "  warm %7.2f / %9.2f ms  ratio %7.1f / %6.1f" % (
                    row["helisynth_warm_ms"], row["helisynth_full_warm_ms"], row["warm_ratio"], row["warm_ratio_full"])
            rows.append(row)
            print("n = %2d  helisynth %8.2f ms  --no-reduce %9.2f ms  cvxopt %10.2f ms  ratio %7.1f / %6.1f%s"
                  "  t* %.9f %.9f %.9f" % (n, row["helisynth_ms"], row["helisynth_full_ms"], row["cvxopt_ms"],
                                           row["ratio"], row["ratio_full"], warm_text, t["helisynth"],
                                           t["helisynth_full"], t["cvxopt"]), file=sys.stderr, flush=True)
    print(json.dumps(rows, indent=1))
    return 0


def polytopic_timing(args):
    """Issue 15's benchmark: helisynth, CVXOPT and CSDP on problems/polytopic-0.5.json, runs
    alternating, medians of K (see the module docstring for what each time covers)."""
    path = os.path.abspath(args.polytopic_problem)
    script = os.path.join(ROOT, "scripts", "reference_lmi.py")
    times = {k: [] for k in ("helisynth_process", "helisynth_solve", "cvxopt_process", "cvxopt_solve",
                             "csdp_process", "csdp_export_process")}
    t = {}
    notes = {}
    with tempfile.TemporaryDirectory() as tmp:
        dat = os.path.join(tmp, "reference.dat-s")
        p, _ = run([sys.executable, script, "sdpa", path, "-o", dat])
        if p.returncode != 0:
            raise SystemExit("reference_lmi.py sdpa failed: %s" % p.stderr.strip()[-300:])
        exported = os.path.join(tmp, "export.dat-s")
        p, _ = run([args.helisynth, "export", path, "--format", "sdpa", "--no-radius", "-o", exported])
        if p.returncode != 0 or not os.path.exists(exported):
            notes["csdp_export"] = "helisynth export failed: %s" % (p.stderr or p.stdout).strip()[-200:]
            exported = None
        for _ in range(args.polytopic_timing):
            h = solve_helisynth(args.helisynth, path, tmp)
            if h["ok"]:
                times["helisynth_process"].append(h["process"])
                times["helisynth_solve"].append(h["solve"])
                t["helisynth"] = h["t"]
            else:
                notes["helisynth"] = h["error"]
            p, wall = run([sys.executable, script, "solve-problem", path, "--route", "cvxopt"])
            if p.returncode == 0:
                r = json.loads(p.stdout)["cvxopt"]
                times["cvxopt_process"].append(wall)
                times["cvxopt_solve"].append(r["seconds"])
                t["cvxopt"] = r["t_star"]
            else:
                notes["cvxopt"] = p.stderr.strip()[-200:]
            c = solve_csdp(dat, tmp)
            if c["ok"]:
                times["csdp_process"].append(c["process"])
                t["csdp"] = c["t"]
            else:
                notes["csdp"] = c.get("error", "code %s" % c.get("code"))
            if exported:
                c = solve_csdp(exported, tmp)
                if c["ok"]:
                    times["csdp_export_process"].append(c["process"])
                    t["csdp_export"] = c["t"]
                else:
                    notes["csdp_export"] = c.get("error", "code %s" % c.get("code"))
    med = statistics.median
    out = {"problem": os.path.relpath(path, ROOT), "runs": args.polytopic_timing,
           "median_ms": {k: 1e3 * med(v) for k, v in times.items() if v},
           "all_ms": {k: [1e3 * x for x in v] for k, v in times.items() if v}, "t_star": t, "failures": notes}
    m = out["median_ms"]
    if "helisynth_process" in m:
        out["ratios"] = {"cvxopt_process / helisynth_process": m["cvxopt_process"] / m["helisynth_process"]
                         if "cvxopt_process" in m else None,
                         "cvxopt_solve / helisynth_solve": m["cvxopt_solve"] / m["helisynth_solve"]
                         if "cvxopt_solve" in m else None,
                         "csdp_process / helisynth_process": m["csdp_process"] / m["helisynth_process"]
                         if "csdp_process" in m else None}
    print(json.dumps(out, indent=1))
    return 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--helisynth", default=os.path.join(ROOT, "build", "helisynth"))
    ap.add_argument("--bench", default=os.path.join(ROOT, "build", "bench", "bench_synth"),
                    help="bench_synth, for --paper-ratio's warm solve (skipped when missing)")
    ap.add_argument("--cases", type=int, default=24, help="generated cases")
    ap.add_argument("--seed", type=int, default=2023)
    ap.add_argument("--json", action="store_true", help="JSON on stdout instead of the table")
    ap.add_argument("--paper-ratio", type=int, default=0, metavar="K",
                    help="only time the paper problem, K alternating runs per solver")
    ap.add_argument("--scaling", type=int, default=0, metavar="K",
                    help="only time the paper's LMI at n channels against cvxopt, K alternating runs (n <= 6)")
    ap.add_argument("--scaling-n", type=int, nargs="+", default=[1, 2, 3, 4, 6, 8, 12, 16], metavar="N")
    ap.add_argument("--polytopic-timing", type=int, default=0, metavar="K", nargs="?", const=5,
                    help="only time helisynth, CVXOPT and CSDP on --polytopic-problem, K runs (default 5)")
    ap.add_argument("--polytopic-problem", default=os.path.join(ROOT, "problems", "polytopic-0.5.json"))
    ap.add_argument("--replay-timing", type=int, default=0, metavar="K",
                    help="only time one 20 s replay: helisynth against scipy solve_ivp (RK45), K alternating runs")
    args = ap.parse_args(argv)
    if args.replay_timing > 0:
        import peer_replay  # numpy, scipy and sympy: loaded only for this mode
        return peer_replay.replay_timing(args)
    if args.polytopic_timing > 0:
        return polytopic_timing(args)
    if args.paper_ratio > 0:
        return paper_ratio(args)
    if args.scaling > 0:
        return scaling(args)

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, doc in bundled_cases() + generated_cases(args.cases, args.seed):
            path = os.path.join(tmp, "p.json")
            with open(path, "w") as fh:
                json.dump(doc, fh)
            dat = os.path.join(tmp, "p.dat-s")
            p, _ = run([args.helisynth, "export", path, "--format", "sdpa", "--no-radius", "-o", dat])
            if p.returncode != 0:
                raise SystemExit("export failed for %s: %s" % (name, p.stderr))
            row = {"case": name, "n": doc["lmi"].get("channels", 4),
                   "helisynth": solve_helisynth(args.helisynth, path, tmp),
                   "cvxopt": solve_cvxopt(problem_to_spec(doc)),
                   "csdp": solve_csdp(dat, tmp),
                   "sdpa": solve_sdpa(dat, tmp)}
            rows.append(row)

    peers = ("cvxopt", "csdp", "sdpa")
    worst = {q: 0.0 for q in peers}
    worst_any = {q: 0.0 for q in peers}  # including answers the peer did not call optimal
    for r in rows:
        h = r["helisynth"]
        r["diff"] = {}
        for q in peers:
            if h["ok"] and "t" in r[q]:
                d = abs(r[q]["t"] - h["t"])
                r["diff"][q] = d
                worst_any[q] = max(worst_any[q], d)
                if r[q]["ok"]:
                    worst[q] = max(worst[q], d)

    def ratio(q, key_peer, key_self):
        vals = [r[q][key_peer] / r["helisynth"][key_self] for r in rows
                if r["helisynth"]["ok"] and r[q].get(key_peer) and r["helisynth"].get(key_self)]
        return statistics.median(vals) if vals else None

    summary = {
        "largest_abs_disagreement": worst,
        "largest_abs_disagreement_including_unconverged_peers": worst_any,
        "feasible_cases": sum(1 for r in rows if r["helisynth"].get("status") == "feasible"),
        "cases": len(rows),
        "median_time_ratio_peer_over_helisynth": {
            "cvxopt_solve / helisynth_solve": ratio("cvxopt", "solve", "solve"),
            "csdp_process / helisynth_process": ratio("csdp", "process", "process"),
            "sdpa_process / helisynth_process": ratio("sdpa", "process", "process"),
        },
        "peer_failures": {q: [r["case"] for r in rows if not r[q]["ok"]] for q in peers},
        "helisynth_failures": [r["case"] for r in rows if not r["helisynth"]["ok"]],
    }
    if args.json:
        json.dump({"cases": rows, "summary": summary}, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0

    def fmt(s):
        return ("%.9f" % s["t"]) if "t" in s else "failed"

    print("%-34s %2s %-10s %14s %14s %14s %14s %9s %9s" % ("case", "n", "status", "helisynth", "cvxopt", "csdp",
                                                          "sdpa", "h ms", "cvx ms"))
    for r in rows:
        h = r["helisynth"]
        print("%-34s %2d %-10s %14s %14s %14s %14s %9.2f %9.2f" % (
            r["case"], r["n"], h.get("status", "error"), fmt(h), fmt(r["cvxopt"]) + ("" if r["cvxopt"]["ok"] else "*"),
            fmt(r["csdp"]) + ("" if r["csdp"]["ok"] else "*"), fmt(r["sdpa"]) + ("" if r["sdpa"]["ok"] else "*"),
            1e3 * h.get("solve", float("nan")), 1e3 * r["cvxopt"].get("solve", float("nan"))))
    print("(* = the peer did not report full success; left out of the disagreement)")
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
