#!/usr/bin/python3
"""Figures like the paper's (Li et al., Aerospace 10(8):696, 2023, Section 4) from a
`helisynth simulate --csv` trajectory.

    scripts/plot.py RUN.csv [--cert CERT | --problem PROBLEM] [--out DIR]   Figures 1-4 and 7 of one run
    scripts/plot.py BLF.csv --compare QUAD.csv [--cert CERT] [--out DIR]     also Figures 5-6 (blf vs quadratic)

Figure 1: outputs h, phi, theta, psi with their references; 2: velocities v, p, q, r with the
observer's estimates; 3: estimation errors x2 - x2hat; 4: inputs Tm, tau_x, tau_y, tau_z;
5: tracking errors e1 of both laws with the bounds +-kb1; 6: velocities of both laws;
7 (not in the paper): velocity tracking errors e2 with the bounds +-kb2 (the barrier's second
constraint). Each is a 2 x 2 grid of panels (a)-(d), as in the paper.

With --cert (its embedded problem) or --problem, the rate box lmi.lipschitz.rates (the domain the
certificate covers: x2 and x2hat must keep |p|, |q|, |r| inside it) is drawn on the p, q, r panels
of Figures 2 and 6; without lmi.lipschitz.rates no box is drawn (and the script says so).
The kb1 and kb2 bounds come from the CSV's own kb1_* and kb2_* columns.

Run it with /usr/bin/python3 (Debian's numpy and matplotlib).
Exit: 0 written, 2 bad input (one line on stderr).
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

OUTPUTS = [("h", "h [m]"), ("phi", r"$\phi$ [rad]"), ("theta", r"$\theta$ [rad]"),
           ("psi", r"$\psi$ [rad]")]
VELOCITIES = [("v", "v [m/s]"), ("p", "p [rad/s]"), ("q", "q [rad/s]"), ("r", "r [rad/s]")]
INPUTS = [("Tm", "$T_m$ [N]"), ("tau_x", r"$\tau_x$ [N m]"), ("tau_y", r"$\tau_y$ [N m]"),
          ("tau_z", r"$\tau_z$ [N m]")]
REFERENCE = {"h": "hd", "phi": "phid", "theta": "thetad", "psi": "psid"}
RATES = ["p", "q", "r"]
BOX_STYLE = {"color": "tab:red", "ls": "--", "lw": 1.2}  # the rate box (tests look for this red)
E2 = [("v", "$e_2$ v [m/s]"), ("p", "$e_2$ p [rad/s]"), ("q", "$e_2$ q [rad/s]"), ("r", "$e_2$ r [rad/s]")]


def fail(message):
    print(f"plot.py: {message}", file=sys.stderr)
    sys.exit(2)


def needed_columns():
    names = ["t"]
    for name, _ in OUTPUTS:
        names += [name, REFERENCE[name], "e1_" + name, "kb1_" + name]
    for name, _ in VELOCITIES:
        names += [name, name + "_hat", "e2_" + name, "kb2_" + name]
    return names + [name for name, _ in INPUTS]


def load(path):
    """The CSV as a dict of columns (numpy arrays), keyed by the header names."""
    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline().strip().split(",")
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except OSError as e:
        fail(f"{path}: cannot read ({e.strerror})")
    except (ValueError, UnicodeDecodeError) as e:
        fail(f"{path}: not a numeric CSV from `helisynth simulate --csv` ({str(e).splitlines()[0]})")
    if data.shape[0] == 0:
        fail(f"{path}: has no rows")
    if data.shape[1] != len(header):
        fail(f"{path}: {data.shape[1]} columns but {len(header)} names")
    missing = [n for n in needed_columns() if n not in header]
    if missing:
        fail(f"{path}: no column {', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''} "
             "(not a `helisynth simulate --csv` trajectory?)")
    return {name: data[:, i] for i, name in enumerate(header)}


def rate_box(path, kind):
    """lmi.lipschitz.rates of a problem, or of a certificate's embedded problem; None if absent."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        fail(f"--{kind} {path}: cannot read ({e.strerror})")
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        fail(f"--{kind} {path}: not JSON ({e})")
    if not isinstance(doc, dict):
        fail(f"--{kind} {path}: not a JSON object")
    if kind == "cert":
        if doc.get("format") != "helisynth-certificate" and "problem" not in doc:
            fail(f"--cert {path}: not a helisynth certificate (no embedded problem)")
        doc = doc.get("problem")
        pointer = "/problem/lmi/lipschitz/rates"
    else:
        pointer = "/lmi/lipschitz/rates"
    rates = ((doc or {}).get("lmi") or {}).get("lipschitz", {}) or {}
    rates = rates.get("rates") if isinstance(rates, dict) else None
    if rates is None:
        return None
    if (not isinstance(rates, list) or len(rates) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in rates)):
        fail(f"--{kind} {path}: {pointer}: not three positive numbers")
    return [float(v) for v in rates]


def grid(title):
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharex=True)
    fig.suptitle(title)
    return fig, axes.ravel()


def finish(fig, axes, path, legend="best"):
    for i, ax in enumerate(axes):
        ax.set_title(f"({'abcd'[i]})", loc="left", fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc=legend)
    for ax in axes[2:]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(path)


def figure(path, title, channels, curves, ylabel="{}", bounds=None, legend="best", box=None):
    """One 2 x 2 figure, a panel per channel (name, label). Each curve is
    (run, column(run, name) -> values, line style, legend text(name)); `bounds` names the
    column of a symmetric bound drawn as +-bound; `box` the rate box [p, q, r] drawn as
    +-box on the p, q, r panels."""
    fig, axes = grid(title)
    for ax, (name, label) in zip(axes, channels):
        for run, column, style, text in curves:
            ax.plot(run["t"], column(run, name), style, label=text(name))
        if bounds is not None:
            kb = curves[0][0][bounds + name]
            sub = bounds.rstrip("_")[-2:]
            ax.plot(curves[0][0]["t"], kb, "r:", lw=1.2, label=rf"$\pm k_{{{sub}}}$")
            ax.plot(curves[0][0]["t"], -kb, "r:", lw=1.2)
        if box is not None and name in RATES:
            b = box[RATES.index(name)]
            ax.axhline(b, label=f"rate box $\\pm${b:g}", **BOX_STYLE)
            ax.axhline(-b, **BOX_STYLE)
        ax.set_ylabel(ylabel.format(label))
    finish(fig, axes, path, legend)


def own(run, name):
    return run[name]


def estimate(run, name):
    return run[name + "_hat"]


def single_run_figures(run, out, box=None, quad=None):
    figure(os.path.join(out, "fig1_outputs.png"),
           "Figure 1: control outputs and their references", OUTPUTS,
           [(run, own, "-", str),
            (run, lambda r, n: r[REFERENCE[n]], "--", lambda n: REFERENCE[n])])
    figure(os.path.join(out, "fig2_velocities.png"),
           "Figure 2: velocities and their observer estimates", VELOCITIES,
           [(run, own, "-", str), (run, estimate, "--", lambda n: n + " estimate")], box=box)
    figure(os.path.join(out, "fig3_estimation_errors.png"),
           r"Figure 3: estimation errors $x_2 - \hat{x}_2$", VELOCITIES,
           [(run, lambda r, n: own(r, n) - estimate(r, n), "-", lambda n: n + r" $-$ estimate")])
    figure(os.path.join(out, "fig4_inputs.png"), "Figure 4: inputs", INPUTS,
           [(run, own, "-", str)])
    curves = [(run, lambda r, n: r["e2_" + n], "-", lambda n: "blf" if quad is not None else "$e_2$")]
    if quad is not None:
        curves.append((quad, lambda r, n: r["e2_" + n], "--", lambda n: "quadratic"))
    figure(os.path.join(out, "fig7_velocity_errors.png"),
           "Figure 7 (not in the paper): velocity errors $e_2$ with the bounds $\\pm k_{b2}$", E2,
           curves, bounds="kb2_", legend="center right")


def comparison_figures(blf, quad, out, box=None):
    def laws(column):
        return [(blf, column, "-", lambda n: "blf (proposed)"),
                (quad, column, "--", lambda n: "quadratic")]

    # The errors start and peak on the left and the bounds run along the edges: keep the
    # legend clear of both.
    figure(os.path.join(out, "fig5_tracking_errors.png"),
           "Figure 5: tracking errors $e_1$, barrier law vs quadratic backstepping", OUTPUTS,
           laws(lambda r, n: r["e1_" + n]), ylabel="$e_1$ {}", bounds="kb1_",
           legend="center right")
    figure(os.path.join(out, "fig6_velocity_comparison.png"),
           "Figure 6: velocities, barrier law vs quadratic backstepping", VELOCITIES, laws(own),
           box=box)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", help="trajectory from `helisynth simulate --csv` (the blf run "
                                    "when --compare is given)")
    parser.add_argument("--compare", metavar="QUAD_CSV",
                        help="the same scenario under --law quadratic: adds Figures 5-6")
    parser.add_argument("--out", default=".", help="folder for the PNG files (default: .)")
    parser.add_argument("--tmax", type=float, help="plot only t <= TMAX (e.g. the transient)")
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--cert", help="certificate whose embedded problem's lmi.lipschitz.rates is "
                                       "drawn as the rate box")
    source.add_argument("--problem", help="problem whose lmi.lipschitz.rates is drawn as the rate box")
    args = parser.parse_args()
    box = None
    if args.cert or args.problem:
        box = rate_box(args.cert or args.problem, "cert" if args.cert else "problem")
        print(f"plot.py: rate box {box} from {args.cert or args.problem}" if box else
              f"plot.py: {args.cert or args.problem} has no lmi.lipschitz.rates: no rate box drawn")

    def clip(run):
        if args.tmax is None:
            return run
        keep = run["t"] <= args.tmax
        return {k: v[keep] for k, v in run.items()}

    run = clip(load(args.csv))
    quad = clip(load(args.compare)) if args.compare else None
    if run["t"].size == 0 or (quad is not None and quad["t"].size == 0):
        fail(f"--tmax {args.tmax}: no sample at t <= {args.tmax}")
    try:
        os.makedirs(args.out, exist_ok=True)
    except OSError as e:
        fail(f"--out {args.out}: cannot create the folder ({e.strerror})")
    single_run_figures(run, args.out, box, quad)
    if quad is not None:
        comparison_figures(run, quad, args.out, box)


if __name__ == "__main__":
    main()
