#!/usr/bin/env python3
"""Plots a helisynth sweep (JSON Lines from `helisynth sweep` or `helisynth merge`).

Two keys: a filled contour of a record field (default t*) over the grid, with the feasibility
frontier t* = 0 drawn and the feasible points marked. One key: the field against the key.

    /usr/bin/python3 scripts/plot_sweep.py out/paper-M1-M2.jsonl --x lmi.M1 --y lmi.M2 \\
        --out docs/sweep/paper-tstar-M1-M2.png
"""
import argparse
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    with open(path) as f:
        lines = [json.loads(line) for line in f if line.strip()]
    if not lines or "helisynth_sweep" not in lines[0]:
        sys.exit(f"{path}: not a helisynth sweep JSON Lines file (no header line)")
    return lines[0], lines[1:]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep")
    ap.add_argument("--x", required=True, help="key on the horizontal axis")
    ap.add_argument("--y", help="key on the vertical axis (two-key contour plot)")
    ap.add_argument("--field", default="t", help="record field to plot (default t, i.e. t*)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--out", required=True, help="PNG to write")
    a = ap.parse_args()

    header, records = load(a.sweep)
    keys = [axis["key"] for axis in header["axes"]]
    for k in [a.x] + ([a.y] if a.y else []):
        if k not in keys:
            sys.exit(f"{a.sweep}: the sweep does not vary {k} (it varies {', '.join(keys)})")
    if len(records) != header["points"]:
        sys.exit(f"{a.sweep}: {len(records)} records for {header['points']} points (merge the shards first)")

    def value(r):
        v = r.get(a.field)
        return np.nan if v is None else float(v)

    fig, ax = plt.subplots(figsize=(5.6, 4.2), dpi=100)
    if a.y:
        xs = sorted({r["values"][a.x] for r in records})
        ys = sorted({r["values"][a.y] for r in records})
        z = np.full((len(ys), len(xs)), np.nan)
        feasible = np.zeros_like(z, dtype=bool)
        for r in records:
            i, j = ys.index(r["values"][a.y]), xs.index(r["values"][a.x])
            z[i, j] = value(r)
            feasible[i, j] = r["status"] == "feasible"
        X, Y = np.meshgrid(xs, ys)
        cs = ax.contourf(X, Y, z, levels=20, cmap="viridis")
        fig.colorbar(cs, ax=ax, label=a.field + ("*" if a.field == "t" else ""))
        if a.field == "t" and np.nanmin(z) < 0 < np.nanmax(z):
            frontier = ax.contour(X, Y, z, levels=[0.0], colors="white", linewidths=2)
            ax.clabel(frontier, fmt={0.0: "t* = 0"}, fontsize=8)
        ax.scatter(X[feasible], Y[feasible], s=6, c="white", marker="o", label="feasible (t* < 0)")
        ax.scatter(X[~feasible], Y[~feasible], s=6, c="black", marker="x", label="not feasible")
        ax.set_ylabel(a.y)
        ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    else:
        pts = sorted((r["values"][a.x], value(r), r["status"]) for r in records)
        x = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts])
        ok = np.array([p[2] == "feasible" for p in pts])
        ax.plot(x, y, "-", color="0.6")
        ax.plot(x[ok], y[ok], "o", ms=4, label="feasible")
        ax.plot(x[~ok], y[~ok], "x", ms=4, label="not feasible")
        if a.field == "t":
            ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel(a.field)
        ax.legend(fontsize=7)
    ax.set_xlabel(a.x)
    ax.set_title(a.title or f"{header.get('points')} points", fontsize=9)
    fig.tight_layout()
    fig.savefig(a.out)
    print(f"plot_sweep.py: wrote {a.out}")


if __name__ == "__main__":
    main()
