#!/usr/bin/python3
"""Figures of a clearance campaign (`helisynth clear`).

    scripts/plot_campaign.py CAMPAIGN.jsonl [--worst WORST.csv] [--out DIR]

campaign-histogram.png: the worst constraint ratio of every sample (the largest |e1|/kb1,
|e2|/kb2, rate-box, attitude-box and actuator ratio of its replay), with 1 (a violation at or
above it) marked; samples that scored +inf (left the plant's domain, non-finite, no verdict;
worst_ratio null in the record) are counted in the title, not drawn.

With --worst (a `helisynth simulate WORST.json --csv WORST.csv` trajectory of the point
`clear --worst-case` wrote): campaign-worst.png, the tracking errors e1 and e2 of the eight
channels against their bounds +-kb1, +-kb2 (the CSV's own kb columns).

Prints one line per figure with what it drew. Run it with /usr/bin/python3 (numpy, matplotlib).
Exit: 0 written, 2 bad input (one line on stderr).
"""
import argparse
import csv
import json
import math
import os
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

E1 = ["h", "phi", "theta", "psi"]
E2 = ["v", "p", "q", "r"]


def fail(message):
    print(f"plot_campaign.py: {message}", file=sys.stderr)
    sys.exit(2)


def load_campaign(path):
    try:
        with open(path) as f:
            lines = [line for line in f.read().splitlines() if line.strip()]
    except OSError as e:
        fail(f"cannot read {path}: {e.strerror}")
    try:
        header = json.loads(lines[0]) if lines else None
        records = [json.loads(line) for line in lines[1:]]
    except json.JSONDecodeError as e:
        fail(f"{path}: not JSON Lines ({e})")
    if not isinstance(header, dict) or header.get("kind") != "campaign":
        fail(f"{path}: line 1 is not a campaign header (kind \"campaign\")")
    return header, records


def histogram(header, records, out):
    finite = [r["worst_ratio"] for r in records if r.get("worst_ratio") is not None]
    infinite = len(records) - len(finite)
    above = sum(1 for v in finite if v >= 1.0)
    fig, ax = plt.subplots(figsize=(7, 4.2))
    if finite:
        ax.hist(finite, bins=max(10, min(60, int(math.sqrt(len(finite))) * 2)), color="tab:blue")
    ax.axvline(1.0, color="tab:red", ls="--", lw=1.5, label="1: a constraint reached")
    # The keys wrapped at the figure's width (a campaign of 8 keys used to run off the edge).
    keys = textwrap.fill(", ".join(k["key"] for k in header.get("keys", [])), width=95)
    ax.set_title(f"{len(records)} samples over {keys}\n{above} with ratio >= 1, {infinite} at +inf (not drawn)",
                 fontsize=8)
    ax.set_xlabel("worst constraint ratio of the replay")
    ax.set_ylabel("samples")
    ax.legend(fontsize=8)
    path = os.path.join(out, "campaign-histogram.png")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"{path}: {len(finite)} finite ratios, {above} >= 1, {infinite} infinite")


def worst_trajectory(csv_path, out):
    try:
        with open(csv_path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {csv_path}: {e.strerror}")
    need = ["t"] + [f"e1_{c}" for c in E1] + [f"e2_{c}" for c in E2] + [f"kb1_{c}" for c in E1] + [f"kb2_{c}" for c in E2]
    if not rows or any(n not in rows[0] for n in need):
        fail(f"{csv_path}: not a simulate --csv trajectory (columns {', '.join(need[:3])}, ...)")
    col = {n: np.array([float(r[n]) for r in rows]) for n in need}
    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True)
    peak = 0.0
    for j, (prefix, bound, names) in enumerate((("e1", "kb1", E1), ("e2", "kb2", E2))):
        for i, c in enumerate(names):
            ax = axes[j][i]
            ax.plot(col["t"], col[f"{prefix}_{c}"], color="tab:blue", lw=1)
            kb = col[f"{bound}_{c}"]
            ax.plot(col["t"], kb, color="tab:red", ls="--", lw=1)
            ax.plot(col["t"], -kb, color="tab:red", ls="--", lw=1)
            ax.set_title(f"${prefix[0]}_{prefix[1]}$ {c}  (bound $\\pm${bound})", fontsize=9)
            peak = max(peak, float(np.max(np.abs(col[f"{prefix}_{c}"]) / kb)))
    for ax in axes[1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(f"worst case found: peak sampled |e|/kb = {peak:.4g}", fontsize=10)
    path = os.path.join(out, "campaign-worst.png")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"{path}: {len(rows)} samples, peak sampled |e|/kb {peak:.6g}")


def main():
    parser = argparse.ArgumentParser(description="Figures of a clearance campaign")
    parser.add_argument("campaign")
    parser.add_argument("--worst", help="simulate --csv trajectory of the worst case")
    parser.add_argument("--out", default=".")
    args = parser.parse_args()
    if not os.path.isdir(args.out):
        fail(f"--out {args.out}: not a folder")
    header, records = load_campaign(args.campaign)
    histogram(header, records, args.out)
    if args.worst:
        worst_trajectory(args.worst, args.out)


if __name__ == "__main__":
    main()
