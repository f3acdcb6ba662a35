#!/usr/bin/python3
"""The certified body-rate envelope of an airframe: the boxes |p| <= P, |q| <= Q, |r| <= R for
which LMI (31) can certify the observer (MODEL.md 4a: M1 = 0, M2 from the airframe over the
box), found with `helisynth frontier` along rays.

    scripts/plot_envelope.py [--problem problems/certified.json] [--rays 9]
                             [--out docs/rate_envelope.png] [--json out/envelope.json]

Panel (a): the frontier along each axis alone (the other two held at the problem's box) and of
a uniform box. Panels (b)-(d): slices of the envelope in the (p, q), (p, r) and (q, r) planes,
the third rate held at the problem's box; each dot is one `frontier` run along a ray from the
origin. The dashed line is the level set M2(box) = M2* computed here with numpy from the
airframe alone (M2* = M2 at the uniform frontier): (31) depends on the box only through M2, so
the dots must lie on it, a check of the frontier runs against MODEL.md 4a.

Run it with /usr/bin/python3 (Debian's numpy and matplotlib) after building build/helisynth.
"""
import argparse
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AXES = ["p", "q", "r"]


def m2_of_box(inertia, box):
    """max over the 8 vertices of sigma_max(D(v))^2, D = d f2 / d w (MODEL.md 4a)."""
    jx, jy, jz = inertia
    a1, a2, a3 = (jy - jz) / jx, (jz - jx) / jy, (jx - jy) / jz
    best = 0.0
    for sp in (-1, 1):
        for sq in (-1, 1):
            for sr in (-1, 1):
                p, q, r = sp * box[0], sq * box[1], sr * box[2]
                D = np.array([[0, a1 * r, a1 * q], [a2 * r, 0, a2 * p], [a3 * q, a3 * p, 0]])
                best = max(best, np.linalg.norm(D, 2) ** 2)
    return best


def frontier(binary, problem, scale, sets=()):
    cmd = [binary, "frontier", problem, "--scale", ",".join(scale), "--json"]
    for key, value in sets:
        cmd += ["--set", f"{key}={value!r}"]
    run = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        sys.exit(f"plot_envelope.py: {' '.join(cmd)} failed ({run.returncode}): {run.stderr.strip()}")
    return json.loads(run.stdout)


def level_set_scale(inertia, direction, fixed_axis, fixed_value, m2_star):
    """s with M2(box) = M2*, box = s * direction on two axes and fixed_value on the third."""
    def box(s):
        b = [0.0, 0.0, 0.0]
        k = 0
        for i in range(3):
            if i == fixed_axis:
                b[i] = fixed_value
            else:
                b[i] = s * direction[k]
                k += 1
        return b
    lo, hi = 0.0, 1.0
    while m2_of_box(inertia, box(hi)) < m2_star:
        hi *= 2
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if m2_of_box(inertia, box(mid)) < m2_star else (lo, mid)
    return 0.5 * (lo + hi)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problem", default=os.path.join(ROOT, "problems/certified.json"))
    ap.add_argument("--binary", default=os.path.join(ROOT, "build/helisynth"))
    ap.add_argument("--rays", type=int, default=9, help="rays per slice")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/rate_envelope.png"))
    ap.add_argument("--json", help="also write the frontier results here")
    args = ap.parse_args()

    try:
        with open(args.problem, encoding="utf-8") as f:
            doc = json.load(f)
        inertia = doc["airframe"]["inertia"]
        box0 = doc["lmi"]["lipschitz"]["rates"]
    except (OSError, ValueError) as e:
        print(f"plot_envelope.py: --problem {args.problem}: cannot read it as JSON ({e})", file=sys.stderr)
        sys.exit(2)
    except (KeyError, TypeError):
        print(f"plot_envelope.py: --problem {args.problem}: needs airframe.inertia and lmi.lipschitz.rates "
              "(the box whose envelope is mapped)", file=sys.stderr)
        sys.exit(2)
    if not os.access(args.binary, os.X_OK):
        print(f"plot_envelope.py: --binary {args.binary}: not an executable (build it first)", file=sys.stderr)
        sys.exit(2)
    key = "lmi.lipschitz.rates"
    solves = 0
    results = {"problem": args.problem, "box": box0}

    uniform = frontier(args.binary, args.problem, [key], sets=[(key, 1.0)])
    solves += uniform["solves"]
    s_uniform = uniform["scale"]
    m2_star = m2_of_box(inertia, [s_uniform] * 3)
    per_axis = []
    for i in range(3):
        r = frontier(args.binary, args.problem, [f"{key}.{i}"])
        solves += r["solves"]
        per_axis.append(r["values"][f"{key}.{i}"])
    results.update(uniform=s_uniform, M2_star=m2_star, per_axis=per_axis, slices={})

    fig, axs = plt.subplots(2, 2, figsize=(8.5, 7.5))
    ax = axs[0][0]
    x = np.arange(3)
    ax.bar(x - 0.2, per_axis, 0.4, label="frontier, one axis scaled")
    ax.bar(x + 0.2, box0, 0.4, label="problem's box")
    ax.axhline(s_uniform, color="k", ls="--", lw=1, label=f"uniform box: {s_uniform:.4g} rad/s")
    ax.set_xticks(x, [f"|{a}| max" for a in AXES])
    ax.set_ylabel("rad/s")
    ax.set_title("(a) largest certified rate per axis")
    ax.legend(fontsize=7)

    thetas = np.linspace(0.05, np.pi / 2 - 0.05, args.rays)
    panels = [((0, 1), 2), ((0, 2), 1), ((1, 2), 0)]
    for n, ((i, j), k) in enumerate(panels):
        ax = axs[(n + 1) // 2][(n + 1) % 2]
        pts, curve = [], []
        for th in thetas:
            d = (np.cos(th), np.sin(th))
            r = frontier(args.binary, args.problem, [f"{key}.{i}", f"{key}.{j}"],
                         sets=[(f"{key}.{i}", float(d[0])), (f"{key}.{j}", float(d[1]))])
            solves += r["solves"]
            pts.append((r["values"][f"{key}.{i}"], r["values"][f"{key}.{j}"]))
        for th in np.linspace(0.0, np.pi / 2, 91):
            d = (np.cos(th), np.sin(th))
            s = level_set_scale(inertia, d, k, box0[k], m2_star)
            curve.append((s * d[0], s * d[1]))
        pts, curve = np.array(pts), np.array(curve)
        results["slices"][f"{AXES[i]}{AXES[j]}"] = pts.tolist()
        ax.plot(curve[:, 0], curve[:, 1], "k--", lw=1, label="M2(box) = M2* (numpy)")
        ax.plot(pts[:, 0], pts[:, 1], "o", ms=4, label="helisynth frontier")
        ax.add_patch(plt.Rectangle((0, 0), box0[i], box0[j], fill=False, ec="tab:green", lw=1.5,
                                   label="problem's box"))
        ax.set_xlabel(f"|{AXES[i]}| max [rad/s]")
        ax.set_ylabel(f"|{AXES[j]}| max [rad/s]")
        ax.set_xlim(0, None)
        ax.set_ylim(0, None)
        ax.set_title(f"({'bcd'[n]}) {AXES[i]}-{AXES[j]} slice, |{AXES[k]}| <= {box0[k]:g}")
        ax.legend(fontsize=7)
    fig.suptitle(f"Certified body-rate envelope (LMI (31) strictly feasible), J = {inertia}; "
                 f"M2* = {m2_star:.5g}", fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    fig.savefig(args.out, dpi=80)
    results["solves"] = solves
    print(f"plot_envelope.py: {args.out}: uniform box {s_uniform:.5g} rad/s, per axis "
          f"{[round(v, 5) for v in per_axis]}, M2* = {m2_star:.6g}, {solves} LMI solves")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
