#!/usr/bin/python3
"""Replays per second of a clearance campaign of the paper's 20 s scenario (issue 16, item 5):
the published gains of problems/paper-gains-replay.json with samples every 1 ms (its scenario.step
set to 0.001 in a temporary copy; the file itself says 0.5 ms), the plant mass drawn in
*0.999:1.001 (the 20 s run holds for every draw), `helisynth clear --samples N -j J --seed 1`.
Reports the median over ROUNDS runs of N / wall time, and N / (user + sys CPU) as the rate the
cores would give if they were idle. Usage: campaign_rate.py HELISYNTH [ROUNDS [N [J]]]"""
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

helisynth = sys.argv[1]
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 5
n = int(sys.argv[3]) if len(sys.argv) > 3 else 1000
jobs = int(sys.argv[4]) if len(sys.argv) > 4 else 2
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
with tempfile.TemporaryDirectory() as tmp:
    problem = json.load(open(os.path.join(root, "problems", "paper-gains-replay.json")))
    problem["scenario"]["step"] = 0.001
    path = os.path.join(tmp, "paper-1ms.json")
    json.dump(problem, open(path, "w"))
    wall, cpu = [], []
    for r in range(rounds):
        out = os.path.join(tmp, f"c{r}.jsonl")
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        proc = subprocess.run([helisynth, "clear", path, "--uncertain", "scenario.plant.mass=*0.999:1.001",
                               "--samples", str(n), "-j", str(jobs), "--seed", "1", "-o", out],
                              capture_output=True, text=True)
        elapsed = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            sys.exit(f"campaign_rate: helisynth clear exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
        records = [json.loads(line) for line in open(out)][1:]
        if len(records) != n or not all(rec["constraints_held"] and rec["steps"] > 0 for rec in records):
            sys.exit("campaign_rate: the campaign did not replay every sample over the horizon")
        used = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        wall.append(n / elapsed)
        cpu.append(n / used)
    print(f"campaign of {n} replays (paper 20 s, 1 ms samples) at -j {jobs}, {rounds} rounds: "
          f"median {statistics.median(wall):.1f} replays/s wall (min {min(wall):.1f}, max {max(wall):.1f}); "
          f"median {statistics.median(cpu):.1f} replays per CPU-second, i.e. {jobs * statistics.median(cpu):.1f}/s "
          f"on {jobs} idle cores; load average {os.getloadavg()[0]:.2f}")
