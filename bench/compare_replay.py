#!/usr/bin/python3
"""Before/after medians of bench_replay measured in the same loop: the binaries (built from
different trees) run alternately, one repetition each per round, so that load changes on a
shared machine hit them alike. Usage: compare_replay.py ROUNDS LABEL=BINARY ..."""
import json
import statistics
import subprocess
import sys

rounds = int(sys.argv[1])
binaries = [arg.split("=", 1) for arg in sys.argv[2:]]
times = {label: {"cpu": [], "real": []} for label, _ in binaries}
for _ in range(rounds):
    for label, binary in binaries:
        out = subprocess.run([binary, "--benchmark_filter=paper_20s_1ms/", "--benchmark_repetitions=1",
                              "--benchmark_format=json"], capture_output=True, text=True, check=True).stdout
        for b in json.loads(out)["benchmarks"]:
            if b.get("run_type") == "iteration":
                times[label]["cpu"].append(b["cpu_time"])
                times[label]["real"].append(b["real_time"])
base = None
for label, _ in binaries:
    cpu = statistics.median(times[label]["cpu"])
    real = statistics.median(times[label]["real"])
    base = base or cpu
    print(f"{label}: median cpu {cpu:.2f} ms, median real {real:.2f} ms over {len(times[label]['cpu'])} runs "
          f"(cpu ratio to {binaries[0][0]}: {cpu / base:.3f})")
