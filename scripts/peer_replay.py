"""compare_peers.py --replay-timing K (issue 16, item 5): one replay of the paper's 20 s scenario
(the published gains of problems/paper-gains-replay.json, samples every 1 ms) by helisynth
against the loop a user would write instead: scipy.integrate.solve_ivp with RK45 (Dormand-Prince
5(4), the method of helisynth's default dopri5) at helisynth's default tolerances (rtol 1e-8,
atol 1e-10), t_eval every 1 ms over 20 s, on the closed-loop right-hand side of
scripts/reference_closed_loop.py (numpy; alpha's jacobians lambdified from sympy once, untimed),
followed by the bound checks a user would then run on the 20,001 samples (|e1| < kb1,
|e2| < kb2, vectorised). helisynth: one replay in-process (build/bench/bench_replay, the same
problem, every step and sample checked, wall time per replay) and the whole `helisynth simulate`
process. The two run alternately, K rounds; the trajectories must agree (final state to 1e-5).
Not the same step sequence: scipy's RK45 controls the error in its own norm (RMS), helisynth's
in the max norm, so their right-hand side evaluations and steps are printed too."""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import reference_closed_loop as rcl  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RTOL, ATOL = 1e-8, 1e-10  # helisynth simulate's defaults


def paper_problem_1ms():
    with open(os.path.join(ROOT, "problems", "paper-gains-replay.json")) as fh:
        problem = json.load(fh)
    problem["scenario"]["step"] = 0.001
    return problem


def scipy_replay(problem, loop, y0):
    """The user's loop: solve_ivp on the samples, then the bounds checked on them."""
    t_eval = np.arange(20001) * 1e-3
    start, cpu_start = time.perf_counter(), time.process_time()
    sol = solve_ivp(loop.rhs, (0.0, 20.0), y0, method="RK45", rtol=RTOL, atol=ATOL, t_eval=t_eval)
    c = loop.controller(sol.t, sol.y)
    held = bool(np.all(np.abs(c["e1"]) < loop.kb1[:, None]) and np.all(np.abs(c["e2"]) < loop.kb2[:, None]))
    seconds, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    if sol.status != 0:
        raise SystemExit("solve_ivp failed: %s" % sol.message)
    return seconds, cpu, sol, held


def bench_replay_ms(bench):
    out = subprocess.run([bench, "--benchmark_filter=paper_20s_1ms/", "--benchmark_repetitions=1",
                          "--benchmark_format=json"], capture_output=True, text=True, check=True).stdout
    runs = [b for b in json.loads(out)["benchmarks"] if b.get("run_type") == "iteration"]
    return runs[0]["real_time"], runs[0]["cpu_time"]


def replay_timing(args):
    problem = paper_problem_1ms()
    law = problem["controller"]["law"]
    loop = rcl.ClosedLoop(problem, law, problem["gains"]["L1"], problem["gains"]["L2"],
                          problem["lmi"]["epsilon"][0], problem["lmi"]["epsilon"][1],
                          {law: rcl.AlphaFunctions(law)})
    y0 = loop.initial_state(problem)
    bench = os.path.join(os.path.dirname(args.bench), "bench_replay")
    sc_s, sc_cpu, h_ms, h_cpu_ms, h_proc = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "paper-1ms.json")
        with open(path, "w") as fh:
            json.dump(problem, fh)
        csv = os.path.join(tmp, "h.csv")
        p = subprocess.run([args.helisynth, "simulate", path, "--csv", csv, "--json", "-q"],
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise SystemExit("helisynth simulate exited %d: %s" % (p.returncode, p.stderr[-300:]))
        summary = json.loads(p.stdout)
        h_final = np.loadtxt(csv, delimiter=",", skiprows=1)[-1, 1:17]
        for _ in range(args.replay_timing):
            seconds, cpu, sol, held = scipy_replay(problem, loop, y0)
            sc_s.append(seconds)
            sc_cpu.append(cpu)
            real, cpu = bench_replay_ms(bench)
            h_ms.append(real)
            h_cpu_ms.append(cpu)
            start = time.perf_counter()
            subprocess.run([args.helisynth, "simulate", path, "-q"], check=True)
            h_proc.append(time.perf_counter() - start)
    diff = float(np.max(np.abs(sol.y[:, -1] - h_final)))
    med = statistics.median
    out = {"runs": args.replay_timing,
           "scipy_rk45_replay_ms": 1e3 * med(sc_s), "scipy_rk45_replay_cpu_ms": 1e3 * med(sc_cpu),
           "scipy_rhs_evals": int(sol.nfev),
           "scipy_constraints_held": held,
           "helisynth_replay_ms": med(h_ms), "helisynth_replay_cpu_ms": med(h_cpu_ms),
           "helisynth_steps": summary["integration"]["steps"],
           "helisynth_constraints_held": summary["constraints_held"],
           "helisynth_simulate_process_ms": 1e3 * med(h_proc),
           "ratio_scipy_over_helisynth_replay": 1e3 * med(sc_s) / med(h_ms),
           "ratio_scipy_over_helisynth_process": med(sc_s) / med(h_proc),
           "cpu_ratio_scipy_over_helisynth_replay": 1e3 * med(sc_cpu) / med(h_cpu_ms),
           "max_abs_final_state_difference": diff,
           "load_average": os.getloadavg()[0]}
    print(json.dumps(out, indent=1))
    if not diff <= 1e-5 or not held or not summary["constraints_held"]:
        print("replay-timing: the two trajectories disagree (final state to 1e-5) or a bound failed",
              file=sys.stderr)
        return 1
    return 0
