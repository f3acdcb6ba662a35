#!/usr/bin/python3
"""The joint rate-attitude envelope: for each rate-box scale s (the box s * [p, q, r]), the largest
attitude-box scale for which LMI (31) in the sound form is still certifiable.

    /usr/bin/python3 scripts/plot_envelope2d.py norm.jsonl polytopic.jsonl \\
        --label "norm bound" --label "polytopic bound" --out docs/envelope2d.png

Input: JSON Lines, one record per rate scale (lines starting with '#' and header lines, objects
without "rates_scale", are skipped):
    {"rates_scale": s, "rates": [p, q, r],
     "attitude_scale_lo": a_lo, "attitude_scale_hi": a_hi, "attitude": [phi, theta],
     "t_lo": t*(a_lo), "t_hi": t*(a_hi)}
a_lo is the largest attitude scale found certifiable (t_lo < 0), a_hi the smallest found not
certifiable (a_hi null: none found); the attitude fields are null where no attitude box is
certifiable at that rate scale (drawn as x on the axis).

x: rate-box scale; y: attitude-box scale. Each file gets its own colour: points at a_lo, a bar up
to a_hi (the bisection bracket), and the certifiable region shaded. The shading is the
conservative staircase: a smaller rate box is certifiable wherever a larger one is, so on
(s_{i-1}, s_i] attitude scales up to a_lo(s_i) are certifiable (s_0 = 0: left of the first point,
that point's a_lo). The printed area (in scale units) is that of the staircase.

Exit: 0 written, 2 bad input (one line on stderr naming the file, line and field; no PNG).
"""
import argparse
import json
import math
import os
import sys

NAME = "plot_envelope2d.py"
FIELDS = ("rates_scale", "rates", "attitude_scale_lo", "attitude_scale_hi", "attitude", "t_lo", "t_hi")


class InputError(Exception):
    pass


def fail(message):
    print(f"{NAME}: {message}", file=sys.stderr)
    sys.exit(2)


def number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_vector(where, name, v, n, nullable):
    if v is None and nullable:
        return
    if not isinstance(v, list) or len(v) != n or not all(number(x) and x > 0 for x in v):
        raise InputError(f"{where}: {name}: expected {n} positive numbers{' or null' if nullable else ''}, got "
                         f"{json.dumps(v)}")


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text")
    records = []
    for n, line in enumerate(lines, 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        where = f"{path}:{n}"
        try:
            r = json.loads(line)
        except json.JSONDecodeError as e:
            raise InputError(f"{where}: not JSON ({e.msg})")
        if not isinstance(r, dict):
            raise InputError(f"{where}: not a JSON object")
        if "rates_scale" not in r:
            if records:
                raise InputError(f"{where}: no 'rates_scale'")
            continue  # a header line
        missing = [k for k in FIELDS if k not in r]
        if missing:
            raise InputError(f"{where}: no {', '.join(repr(k) for k in missing)}")
        s = r["rates_scale"]
        if not (number(s) and s > 0):
            raise InputError(f"{where}: rates_scale: expected a positive number, got {json.dumps(s)}")
        check_vector(where, "rates", r["rates"], 3, False)
        lo, hi = r["attitude_scale_lo"], r["attitude_scale_hi"]
        if lo is None:
            if hi is not None and not (number(hi) and hi > 0):
                raise InputError(f"{where}: attitude_scale_hi: expected a positive number or null")
            if r["attitude"] is not None:
                raise InputError(f"{where}: attitude: must be null when attitude_scale_lo is null")
        else:
            if not (number(lo) and lo > 0):
                raise InputError(f"{where}: attitude_scale_lo: expected a positive number or null, got {json.dumps(lo)}")
            if hi is not None and not (number(hi) and hi >= lo):
                raise InputError(f"{where}: attitude_scale_hi: expected a number >= attitude_scale_lo "
                                 f"({lo:g}) or null, got {json.dumps(hi)}")
            check_vector(where, "attitude", r["attitude"], 2, False)
        for k in ("t_lo", "t_hi"):
            if r[k] is not None and not number(r[k]):
                raise InputError(f"{where}: {k}: expected a number or null, got {json.dumps(r[k])}")
        if lo is not None and number(r["t_lo"]) and r["t_lo"] >= 0:
            raise InputError(f"{where}: t_lo = {r['t_lo']:g} >= 0 at attitude_scale_lo: not certifiable")
        records.append(r)
    if not records:
        raise InputError(f"{path}: no records (lines with 'rates_scale')")
    records.sort(key=lambda r: r["rates_scale"])
    scales = [r["rates_scale"] for r in records]
    if len(set(scales)) != len(scales):
        raise InputError(f"{path}: a rates_scale appears twice")
    return records


def staircase(records):
    """(xs, ys) of the conservative certified region, and its area."""
    xs, ys, area, prev = [0.0], [records[0]["attitude_scale_lo"] or 0.0], 0.0, 0.0
    for r in records:
        s, lo = r["rates_scale"], r["attitude_scale_lo"] or 0.0
        area += (s - prev) * lo
        xs.append(s)
        ys.append(lo)
        prev = s
    return xs, ys, area


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("envelope", nargs="+", help="JSON Lines of the envelope study (one file per curve)")
    ap.add_argument("--label", action="append", help="legend text, once per file in order (default: file name)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--summary", help="also write per-file areas and counts as JSON here")
    a = ap.parse_args()
    if a.label is not None and len(a.label) != len(a.envelope):
        fail(f"--label: {len(a.label)} labels for {len(a.envelope)} files")
    labels = a.label or [os.path.basename(p) for p in a.envelope]
    out_dir = os.path.dirname(os.path.abspath(a.out))
    if not os.path.isdir(out_dir):
        fail(f"--out {a.out}: no folder {out_dir}")
    try:
        curves = [load(p) for p in a.envelope]
    except InputError as e:
        fail(str(e))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    summary = []
    for n, (records, label) in enumerate(zip(curves, labels)):
        colour = f"C{n % 10}"
        xs, ys, area = staircase(records)
        ok = [r for r in records if r["attitude_scale_lo"] is not None]
        none = [r for r in records if r["attitude_scale_lo"] is None]
        ax.fill_between(xs, 0, ys, step="pre", color=colour, alpha=0.22, lw=0)
        ax.step(xs, ys, where="pre", color=colour, lw=1.2)
        base_rates = [v / records[0]["rates_scale"] for v in records[0]["rates"]]
        base_att = [v / ok[0]["attitude_scale_lo"] for v in ok[0]["attitude"]] if ok else None
        text = f"{label}: certified area {area:.3g}"
        if ok:
            x = [r["rates_scale"] for r in ok]
            y = [r["attitude_scale_lo"] for r in ok]
            up = [(r["attitude_scale_hi"] - r["attitude_scale_lo"]) if r["attitude_scale_hi"] is not None else 0
                  for r in ok]
            ax.errorbar(x, y, yerr=[[0] * len(y), up], fmt="o", ms=4, color=colour, capsize=2, lw=0.8,
                        label=text)
            open_top = [r for r in ok if r["attitude_scale_hi"] is None]
            if open_top:
                ax.plot([r["rates_scale"] for r in open_top], [r["attitude_scale_lo"] for r in open_top], "^",
                        color=colour, ms=7)
        else:
            ax.plot([], [], "o", color=colour, label=text)
        if none:
            ax.plot([r["rates_scale"] for r in none], [0] * len(none), "x", color=colour, ms=7, mew=1.5,
                    clip_on=False, label=f"{label}: no attitude box certifiable")
        summary.append({"file": a.envelope[len(summary)], "label": label, "records": len(records),
                        "certifiable": len(ok), "none": len(none), "area": area,
                        "base_rates": base_rates, "base_attitude": base_att})
    ax.set_xlim(0, None)
    top = max([r["attitude_scale_hi"] or r["attitude_scale_lo"] or 0 for c in curves for r in c] + [0])
    ax.set_ylim(0, 1.1 * top if top > 0 else 1)
    ax.set_xlabel("rate-box scale s  (box = s * base rates [p, q, r])")
    ax.set_ylabel("largest certifiable attitude-box scale")
    bases = "; ".join(f"{s['label']}: rates {[round(v, 4) for v in s['base_rates']]} rad/s"
                      + (f", attitude {[round(v, 4) for v in s['base_attitude']]} rad" if s["base_attitude"] else "")
                      for s in summary)
    ax.set_title(a.title or "Certifiable rate and attitude boxes (shaded: certified, bars: bisection bracket)",
                 fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=7, frameon=False)
    fig.text(0.5, 0.01, "scale 1: " + bases, ha="center", fontsize=6)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, a.out)
    if a.summary:
        with open(a.summary, "w", encoding="utf-8") as f:
            json.dump(summary, f, indent=1)
    print(f"{NAME}: wrote {a.out}: " + "; ".join(
        f"{s['label']}: {s['certifiable']} of {s['records']} rate scales certifiable, area {s['area']:.6g}"
        for s in summary))


if __name__ == "__main__":
    main()
