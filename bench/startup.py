#!/usr/bin/python3
"""Start-up, process and solve times of helisynth binaries against a C program that does nothing
and against the CVXOPT reference (issue 18 item 1), side by side in one loop.

    /usr/bin/python3 bench/startup.py [--runs K] [--json] BINARY [BINARY...]

e.g. `bench/startup.py build/helisynth build/helisynth_dynamic` (the static release binary and
the same command line linked against the shared libraries; helisynth_dynamic is built with the
tests when HELISYNTH_STATIC is on). Each of K rounds runs, in turn:
  * `noop`, a C program that does nothing (compiled here with cc -O2, dynamically linked);
  * every BINARY `--version`;
  * every BINARY `synth problems/aerospace2023.json --json -q --no-replay -o TMP` (the paper's
    problem as printed): the process's wall time, and the solve's own "seconds" (the first solve
    of a fresh process: cold caches, and lazy binding in a dynamic binary);
  * the CVXOPT reference process `scripts/reference_lmi.py solve --n 4 --M1 0.2 --M2 0.3` (the
    same LMI, Python start-up, import and solve), and cvxopt.solvers.sdp alone, repeated in this
    process (as scripts/compare_peers.py --paper-ratio times it);
  * with --floor FLOOR (bench/ipopt_floor, built with the benchmarks; default: the build tree's
    when it exists), the floor of an Ipopt-driven process: `FLOOR 0 0 7` (start, Ipopt's option
    registry, Initialize, exit) and `FLOOR 9 25 7` (the same, then the paper synth's 9 Ipopt calls
    and 25 Newton iterations on a 7-variable objective that costs nothing to evaluate), so the
    50x target can be compared with what Ipopt alone leaves for the rest of the process.
Medians of the K rounds and the ratios the issue asks for. Then, once per binary (not timed):
LD_DEBUG=statistics of `--version` (the dynamic loader's relocations and its own start-up
time) and, when `perf` runs here, `perf stat` of `--version` and of the synth (page faults,
task clock; 20 repetitions each).
"""
import argparse
import json
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "scripts"))
PAPER = os.path.join(ROOT, "problems", "aerospace2023.json")


CPU = {}  # command label -> CPU seconds (user + system) of each run, from getrusage of the children


def wall(cmd, env=None, label=None):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    elapsed = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if label:
        CPU.setdefault(label, []).append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    return p, elapsed


def noop_binary(tmp):
    src = os.path.join(tmp, "noop.c")
    with open(src, "w") as f:
        f.write("int main(void) { return 0; }\n")
    exe = os.path.join(tmp, "noop")
    subprocess.run(["cc", "-O2", src, "-o", exe], check=True)
    return exe


def synth_cmd(exe, tmp):
    return [exe, "synth", PAPER, "--json", "-q", "--no-replay", "-o", os.path.join(tmp, "c.json")]


def ld_statistics(exe):
    """The dynamic loader's statistics for `exe --version` (LD_DEBUG=statistics)."""
    env = dict(os.environ, LD_DEBUG="statistics")
    p = subprocess.run([exe, "--version"], capture_output=True, text=True, env=env)
    out = {}
    for key, pat in (("loader_startup_cycles", r"total startup time in dynamic loader:\s*([0-9,]+) cycles"),
                     ("relocations", r"number of relocations:\s*([0-9,]+)"),
                     ("relocations_from_cache", r"number of relocations from cache:\s*([0-9,]+)"),
                     ("relative_relocations", r"number of relative relocations:\s*([0-9,]+)"),
                     ("objects_loaded", r"final number of loaded objects:\s*([0-9,]+)")):
        m = re.search(pat, p.stderr)
        if m:
            out[key] = int(m.group(1).replace(",", ""))
    return out


def perf_stat(cmd):
    """page faults and task clock (ms) of cmd, 20 repetitions, or None when perf cannot run."""
    perf = shutil.which("perf")
    if not perf:
        return None
    p = subprocess.run([perf, "stat", "-x", ",", "-r", "20", "-e", "page-faults,task-clock", *cmd],
                       capture_output=True, text=True)
    got = {}
    for line in p.stderr.splitlines():
        parts = line.split(",")
        if len(parts) > 2 and parts[2] in ("page-faults", "task-clock"):
            try:
                got[parts[2]] = float(parts[0])
            except ValueError:
                return None
    return got if len(got) == 2 else None


def cvxopt_solver():
    import compare_peers as cp
    with open(PAPER) as f:
        spec = cp.problem_to_spec(json.load(f))
    def solve():
        r = cp.solve_cvxopt(spec)
        CPU.setdefault("cvxopt_solve", []).append(r["solve_cpu"])
        return r["solve"]
    return solve


FLOOR_RUNS = {"floor start (0 calls)": ["0", "0", "7"], "floor path (9 calls, 25 Newton)": ["9", "25", "7"]}


def measure(binaries, runs, floor=None):
    med = statistics.median
    times = {"noop": [], "python_process": [], "cvxopt_solve": []}
    if floor:
        for k in FLOOR_RUNS:
            times[k] = []
    for b in binaries:
        times[b + " --version"], times[b + " synth"], times[b + " solve"] = [], [], []
    cvx = cvxopt_solver()
    ref = [sys.executable, os.path.join(ROOT, "scripts", "reference_lmi.py"), "solve",
           "--n", "4", "--M1", "0.2", "--M2", "0.3"]
    with tempfile.TemporaryDirectory() as tmp:
        noop = noop_binary(tmp)
        for _ in range(runs):
            times["noop"].append(wall([noop], label="noop")[1])
            if floor:
                for k, a in FLOOR_RUNS.items():
                    p, w = wall([floor, *a], label=k)
                    if p.returncode != 0:
                        raise SystemExit("%s failed: %s" % (floor, p.stderr.strip()[-300:]))
                    times[k].append(w)
            for b in binaries:
                times[b + " --version"].append(wall([b, "--version"], label=b + " --version")[1])
                p, w = wall(synth_cmd(b, tmp), label=b + " synth")
                if p.returncode not in (0, 1):
                    raise SystemExit("%s synth failed: %s" % (b, p.stderr.strip()[-300:]))
                times[b + " synth"].append(w)
                times[b + " solve"].append(json.loads(p.stdout)["seconds"])
            times["python_process"].append(wall(ref, label="python_process")[1])
            times["cvxopt_solve"].append(cvx())
        out = {"runs": runs, "ms": {k: 1e3 * med(v) for k, v in times.items()},
               "cpu_ms": {k: 1e3 * med(v) for k, v in CPU.items()}, "ratios": {}, "loader": {}, "perf": {}}
        cpu = out["cpu_ms"]
        ms = out["ms"]
        for b in binaries:
            out["ratios"][b] = {
                "version_over_noop": ms[b + " --version"] / ms["noop"],
                "python_process_over_synth_process": ms["python_process"] / ms[b + " synth"],
                "cvxopt_solve_over_cold_solve": ms["cvxopt_solve"] / ms[b + " solve"],
                "cpu_version_over_noop": cpu[b + " --version"] / cpu["noop"] if cpu["noop"] else None,
                "cpu_python_process_over_synth_process": cpu["python_process"] / cpu[b + " synth"]}
            out["loader"][b] = ld_statistics(b)
            out["perf"][b] = {"--version": perf_stat([b, "--version"]), "synth": perf_stat(synth_cmd(b, tmp))}
        if floor:
            out["ratios"]["floor"] = {k: ms["python_process"] / ms[k] for k in FLOOR_RUNS}
        out["loader"]["noop"] = ld_statistics(noop)
        out["perf"]["noop"] = perf_stat([noop])
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("binaries", nargs="+")
    ap.add_argument("--runs", type=int, default=15)
    ap.add_argument("--json", action="store_true")
    default_floor = os.path.join(ROOT, "build", "bench", "ipopt_floor")
    ap.add_argument("--floor", default=default_floor if os.path.exists(default_floor) else None,
                    help="bench/ipopt_floor to run in the loop (default: the build tree's, if built)")
    args = ap.parse_args(argv)
    floor = os.path.abspath(args.floor) if args.floor else None
    out = measure([os.path.abspath(b) for b in args.binaries], args.runs, floor)
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print("medians of %d rounds (ms):" % out["runs"])
    for k, v in out["ms"].items():
        print("  %-60s %9.2f   CPU %9.2f" % (k, v, out["cpu_ms"].get(k, float("nan"))))
    for b, r in out["ratios"].items():
        if b == "floor":
            for k, v in r.items():
                print("python process / %s: %.1fx" % (k, v))
            continue
        print("%s:" % b)
        print("  --version / noop %.2fx; python process / synth process %.1fx; cvxopt solve / cold solve %.1fx"
              % (r["version_over_noop"], r["python_process_over_synth_process"], r["cvxopt_solve_over_cold_solve"]))
        print("  CPU: python process / synth process %.1fx" % r["cpu_python_process_over_synth_process"])
    for b, s in out["loader"].items():
        print("loader %s: %s" % (b, s))
    for b, s in out["perf"].items():
        print("perf stat %s: %s" % (b, s))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
