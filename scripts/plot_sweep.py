#!/usr/bin/python3
"""Plots a helisynth sweep: the JSON Lines of `helisynth sweep` or `helisynth merge`, or the CSV of
`helisynth sweep -o FILE.csv` (leading `#` comment lines are skipped; the format is recognised by
the content, not the file name).

Two keys (--x, --y): a filled contour of a record field (default t, i.e. t*) over the grid, with the
frontier t* = 0 and every point marked by its outcome. One key (--x): the field against the key,
one line per combination of the other varied keys.

    /usr/bin/python3 scripts/plot_sweep.py out/paper-M1-M2.jsonl --x lmi.M1 --y lmi.M2 \\
        --out docs/sweep/paper-tstar-M1-M2.png

Fields are the record's names as the CSV spells them: t, gamma, eps.2, L1_norm, newton,
replay.max_rate_ratio.0, replay.max_e1_ratio.3, ... (an unknown or non-numeric field is refused
with the list of the numeric ones, exit 2).

Outcome markers: feasible (t* < 0, replay held or not run), "LMI feasible, replay failed" (replay
left the rate box or broke a constraint: status feasible, replay.constraints_held false),
infeasible, inaccurate, error/invalid.

Solver noise is not drawn as a pattern: t* and gamma are known only to within the duality gap,
the solver stops at gap <= gap_tol * max(1, |t|) (`helisynth sweep --gap-tol`, default 1e-8; the
records carry no gap, so give the sweep's --gap-tol here when it was not the default; a record
field `gap` is used when present). Colour levels are never closer than that floor, and a field
whose whole range is below it is drawn in one colour and said to be constant. --floor sets the
floor for any field.

--summary FILE writes what was drawn (counts per outcome, floor, range, levels) as JSON.
Exit: 0 written, 2 bad input (one line on stderr, no PNG written).
"""
import argparse
import csv
import io
import json
import math
import os
import sys

NAME = "plot_sweep.py"
DEFAULT_GAP_TOL = 1e-8  # helisynth sweep --gap-tol's default
GAP_FIELDS = ("t", "gamma")  # the fields the duality gap bounds
OUTCOMES = [  # (key, legend, marker, face colour, edge colour)
    ("feasible", "feasible (t* < 0)", "o", "white", "black"),
    ("replay_failed", "LMI feasible, replay failed", "^", "red", "black"),
    ("infeasible", "infeasible", "x", "black", "black"),
    ("inaccurate", "inaccurate", "D", "orange", "black"),
    ("error", "error / invalid", "s", "0.6", "black"),
]


class InputError(Exception):
    pass


def fail(message):
    print(f"{NAME}: {message}", file=sys.stderr)
    sys.exit(2)


# ---------------------------------------------------------------------------- reading


def flatten(value, prefix, out):
    """The CSV's names for a JSON record: objects and arrays joined with '.', indices as numbers."""
    if isinstance(value, dict):
        for k, v in value.items():
            flatten(v, f"{prefix}.{k}" if prefix else k, out)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            flatten(v, f"{prefix}.{i}", out)
    else:
        out[prefix] = value


def flat_record(record):
    out = {}
    for k, v in record.items():
        if k == "values" and isinstance(v, dict):
            out.update(v)  # the varied keys, under their own names (as in the CSV)
        else:
            flatten(v, k, out)
    return out


def csv_value(text):
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return float(text)
    except ValueError:
        return text


def read_jsonl(path, lines):
    header, records = None, []
    for number, line in lines:
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as e:
            raise InputError(f"{path}:{number}: not JSON ({e.msg})")
        if not isinstance(obj, dict):
            raise InputError(f"{path}:{number}: not a JSON object")
        if "helisynth_sweep" in obj:
            if header is not None or records:
                raise InputError(f"{path}:{number}: a second header line (merge shards with `helisynth merge`)")
            header = obj
            continue
        if header is None:
            raise InputError(f"{path}:{number}: no helisynth sweep header line before the records")
        for key in ("index", "status", "values"):
            if key not in obj:
                raise InputError(f"{path}:{number}: record has no '{key}'")
        records.append(flat_record(obj))
    if header is None:
        raise InputError(f"{path}: not a helisynth sweep (no header line)")
    axes = header.get("axes")
    if not isinstance(axes, list) or not all(isinstance(a, dict) and "key" in a for a in axes):
        raise InputError(f"{path}: header has no 'axes' list")
    keys = [a["key"] for a in axes]
    points = header.get("points")
    if isinstance(points, int) and len(records) != points:
        raise InputError(f"{path}: {len(records)} records for {points} points (a shard: merge the shards "
                         "with `helisynth merge`; an interrupted sweep: finish it with --resume)")
    return header, keys, records


def read_csv(path, lines):
    text = "\n".join(line for _, line in lines) + "\n"
    rows = list(csv.reader(io.StringIO(text)))
    names = rows[0]
    first = lines[0][0]
    if "index" not in names or "status" not in names:
        raise InputError(f"{path}:{first}: not a helisynth sweep CSV (no 'index' and 'status' columns)")
    i_index, i_status = names.index("index"), names.index("status")
    keys = names[i_index + 1:i_status]  # the varied keys sit between index and status
    if not keys:
        raise InputError(f"{path}:{first}: no varied key columns between 'index' and 'status'")
    records = []
    for (number, _), row in zip(lines[1:], rows[1:]):
        if len(row) != len(names):
            raise InputError(f"{path}:{number}: {len(row)} fields for {len(names)} columns")
        records.append({n: csv_value(v) for n, v in zip(names, row)})
    return {}, keys, records


def load(path):
    """(header, varied keys, flat records) of a sweep in either format."""
    try:
        with open(path, encoding="utf-8") as f:
            raw = f.read()
    except OSError as e:
        raise InputError(f"{path}: cannot read ({e.strerror})")
    except UnicodeDecodeError:
        raise InputError(f"{path}: not UTF-8 text")
    lines = [(n, line) for n, line in enumerate(raw.splitlines(), 1)
             if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{path}: no records")
    if lines[0][1].lstrip().startswith("{"):
        header, keys, records = read_jsonl(path, lines)
    else:
        header, keys, records = read_csv(path, lines)
    if not records:
        raise InputError(f"{path}: the sweep has no records")
    seen = set()
    for r in records:
        if r.get("index") in seen:
            raise InputError(f"{path}: point {r.get('index')} appears twice (shards merged twice?)")
        seen.add(r.get("index"))
    return header, keys, records


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def numeric_fields(records):
    """Fields with a number in at least one record, in first-seen order."""
    seen = {}
    for r in records:
        for k, v in r.items():
            if k not in seen:
                seen[k] = False
            if is_number(v):
                seen[k] = True
    return [k for k, numeric in seen.items() if numeric], list(seen)


def check_field(path, field, keys, records):
    numeric, every = numeric_fields(records)
    available = [k for k in numeric if k not in keys and k != "index"]
    if field in numeric:
        return
    if field in every:
        empty = all(r.get(field) in (None, "") for r in records)
        raise InputError(f"{path}: --field {field}: " + ("empty in every record" if empty else "not numeric")
                         + f" (numeric fields: {', '.join(available)})")
    children = [k for k in every if k.startswith(field + ".")]
    if children:
        raise InputError(f"{path}: --field {field}: not a number but a group; its fields: "
                         f"{', '.join(children)}")
    raise InputError(f"{path}: --field {field}: no such field; available: {', '.join(available)}")


def outcome(r):
    status = r.get("status")
    if status == "feasible":
        held = r.get("replay.constraints_held")
        if held is False or r.get("replay.failure.kind") not in (None, ""):
            return "replay_failed"
        return "feasible"
    if status in ("infeasible", "inaccurate"):
        return status
    return "error"


def value(r, field):
    v = r.get(field)
    return float(v) if is_number(v) else math.nan


def noise_floor(args, header, records, field):
    """(floor, reason): variation below the floor is solver noise, not a pattern."""
    if args.floor is not None:
        return args.floor, f"--floor {args.floor:g}"
    if field not in GAP_FIELDS:
        return 0.0, None
    gaps = [r["gap"] for r in records if is_number(r.get("gap"))]
    if gaps:
        return max(gaps), "the records' largest duality gap"
    gap_tol = args.gap_tol
    source = f"--gap-tol {gap_tol:g}"
    solver = header.get("solver") if isinstance(header.get("solver"), dict) else {}
    if args.gap_tol_given is False and is_number(solver.get("gap_tol", header.get("gap_tol"))):
        gap_tol = float(solver.get("gap_tol", header.get("gap_tol")))
        source = f"the sweep's gap_tol {gap_tol:g}"
    t = [abs(value(r, "t")) for r in records if is_number(r.get("t"))]
    return gap_tol * max([1.0] + t), f"duality gap <= {source} * max(1, |t|)"


# ---------------------------------------------------------------------------- drawing


def levels_for(lo, hi, floor, count=20):
    """Contour levels spanning [lo, hi], never closer than floor; None when the range is noise."""
    span = hi - lo
    if not (span > floor) or span == 0.0:
        return None
    n = count if floor <= 0 else max(1, min(count, int(span / floor)))
    return [lo + span * i / n for i in range(n + 1)]


def plot(args, header, keys, records, plt, np):
    field = args.field
    label = "t*" if field == "t" else field
    vals = np.array([value(r, field) for r in records])
    finite = vals[np.isfinite(vals)]
    if finite.size == 0:
        raise InputError(f"{args.sweep}: --field {field}: no record has a number for it")
    lo, hi = float(finite.min()), float(finite.max())
    floor, reason = noise_floor(args, header, records, field)
    levels = levels_for(lo, hi, floor)
    constant = levels is None
    kinds = [outcome(r) for r in records]
    summary = {"field": field, "points": len(records), "min": lo, "max": hi, "range": hi - lo,
               "floor": floor, "floor_reason": reason, "constant": constant,
               "levels": levels, "outcomes": {k: kinds.count(k) for k, *_ in OUTCOMES}}
    note = None
    if constant:
        note = (f"{label} = {0.5 * (lo + hi):.6g} everywhere: range {hi - lo:.2g} <= noise floor "
                f"{floor:.2g}\n({reason})" if floor > 0 else f"{label} = {lo:.6g} everywhere")

    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    if args.y:
        xs = sorted({r[args.x] for r in records if is_number(r.get(args.x))})
        ys = sorted({r[args.y] for r in records if is_number(r.get(args.y))})
        if len(xs) < 2 or len(ys) < 2:
            raise InputError(f"{args.sweep}: a contour needs two or more values of {args.x} and of {args.y}")
        z = np.full((len(ys), len(xs)), np.nan)
        cell = {}
        for r, v in zip(records, vals):
            ij = (ys.index(r[args.y]), xs.index(r[args.x]))
            if ij in cell:
                others = [k for k in keys if k not in (args.x, args.y)]
                raise InputError(f"{args.sweep}: several records at {args.x} = {r[args.x]:g}, "
                                 f"{args.y} = {r[args.y]:g}: the sweep also varies {', '.join(others)}")
            cell[ij] = True
            z[ij] = v
        X, Y = np.meshgrid(xs, ys)
        filled = np.isfinite(z).sum()
        summary["cells"] = int(filled)
        if filled < 4 or len(cell) < 0.5 * z.size:
            # Not a grid (a --zip sweep): colour the points themselves.
            sc = ax.scatter([r[args.x] for r in records], [r[args.y] for r in records], c=vals,
                            cmap="viridis", s=40, vmin=lo, vmax=hi if not constant else lo + 1e-300)
            fig.colorbar(sc, ax=ax, label=label)
        elif constant:
            c = 0.5 * (lo + hi)
            h = max(floor, abs(c) * 1e-12, 1e-300)
            cs = ax.contourf(X, Y, np.where(np.isfinite(z), c, np.nan), levels=[c - h, c + h],
                             cmap="viridis")
            cb = fig.colorbar(cs, ax=ax)
            cb.set_ticks([c])
            cb.set_ticklabels([f"{c:.6g}"], fontsize=8)
            cb.set_label(label)
        else:
            cs = ax.contourf(X, Y, z, levels=levels, cmap="viridis")
            fig.colorbar(cs, ax=ax, label=label)
        if field == "t" and lo < -floor and hi > floor:
            frontier = ax.contour(X, Y, z, levels=[0.0], colors="white", linewidths=2)
            ax.clabel(frontier, fmt={0.0: "t* = 0"}, fontsize=8)
        if field.startswith("replay.max_") and "ratio" in field and lo < 1.0 < hi and filled >= 4:
            edge1 = ax.contour(X, Y, z, levels=[1.0], colors="red", linewidths=1.5, linestyles="--")
            ax.clabel(edge1, fmt={1.0: "ratio = 1"}, fontsize=8)
        for key, text, marker, face, edge in OUTCOMES:
            pts = [(r[args.x], r[args.y]) for r, k in zip(records, kinds) if k == key]
            if pts:
                ax.scatter(*zip(*pts), s=22, marker=marker, c=face if marker != "x" else edge,
                           edgecolors=edge if marker != "x" else None, linewidths=0.7,
                           label=f"{text}: {len(pts)}", zorder=3, clip_on=False)
        ax.set_ylabel(args.y)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=7, frameon=False)
    else:
        others = [k for k in keys if k != args.x]
        groups = {}
        for r, v, k in zip(records, vals, kinds):
            groups.setdefault(tuple(r.get(o) for o in others), []).append((r[args.x], v, k))
        if len(groups) > 10:
            raise InputError(f"{args.sweep}: {len(groups)} combinations of {', '.join(others)} for one --x: "
                             "give --y for a contour")
        labelled = set()
        for combo, pts in sorted(groups.items(), key=lambda g: str(g[0])):
            pts.sort(key=lambda p: p[0])
            x = np.array([p[0] for p in pts], dtype=float)
            y = np.array([p[1] for p in pts])
            name = ", ".join(f"{o} = {c:g}" if is_number(c) else f"{o} = {c}" for o, c in zip(others, combo))
            line, = ax.plot(x, y, "-", lw=1, label=name or None)
            if floor > 0:
                ax.fill_between(x, y - floor, y + floor, color=line.get_color(), alpha=0.2, lw=0)
            for key, text, marker, face, edge in OUTCOMES:
                sel = [i for i, p in enumerate(pts) if p[2] == key]
                if sel:
                    ax.scatter(x[sel], y[sel], s=22, marker=marker, c=face if marker != "x" else edge,
                               edgecolors=edge if marker != "x" else None, linewidths=0.7, zorder=3, clip_on=False,
                               label=None if key in labelled else f"{text}: {summary['outcomes'][key]}")
                    labelled.add(key)
        if constant or hi - lo < 10 * floor:
            c = 0.5 * (lo + hi)
            ax.set_ylim(c - 10 * floor, c + 10 * floor)
            ax.ticklabel_format(axis="y", useOffset=False)
        if field == "t" and lo < 0 < hi:
            ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel(label)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=7, frameon=False)
    ax.set_xlabel(args.x)
    title = args.title or f"{label}: {len(records)} points of {os.path.basename(args.sweep)}"
    if note:
        title += "\n" + note
    ax.set_title(title, fontsize=8)
    fig.tight_layout()
    return fig, summary


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="sweep output: JSON Lines (header line + records) or CSV")
    ap.add_argument("--x", required=True, help="varied key on the horizontal axis")
    ap.add_argument("--y", help="varied key on the vertical axis (two-key contour plot)")
    ap.add_argument("--field", default="t", help="record field to plot (default t, i.e. t*)")
    ap.add_argument("--gap-tol", type=float, default=None,
                    help=f"the sweep's --gap-tol (default {DEFAULT_GAP_TOL:g}, the sweep's default)")
    ap.add_argument("--floor", type=float, default=None,
                    help="variation of the field below this is noise (default: the duality gap for t "
                         "and gamma, 0 otherwise)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--summary", help="also write what was drawn as JSON here")
    ap.add_argument("--out", required=True, help="PNG to write")
    a = ap.parse_args()
    a.gap_tol_given = a.gap_tol is not None
    if a.gap_tol is None:
        a.gap_tol = DEFAULT_GAP_TOL
    if not (a.gap_tol > 0 and math.isfinite(a.gap_tol)):
        fail(f"--gap-tol {a.gap_tol}: must be a positive number")
    if a.floor is not None and not (a.floor >= 0 and math.isfinite(a.floor)):
        fail(f"--floor {a.floor}: must be a number >= 0")
    if a.y is not None and a.y == a.x:
        fail(f"--y {a.y}: the same key as --x")

    try:
        header, keys, records = load(a.sweep)
        for opt, k in (("--x", a.x), ("--y", a.y)):
            if k is not None and k not in keys:
                raise InputError(f"{a.sweep}: {opt} {k}: the sweep does not vary it (it varies {', '.join(keys)})")
        for opt, k in (("--x", a.x), ("--y", a.y)):
            bad = [r.get(k) for r in records if k is not None and not is_number(r.get(k))]
            if bad:
                raise InputError(f"{a.sweep}: {opt} {k}: not a number in every record (e.g. {bad[0]!r}); "
                                 "plot a numeric key")
        check_field(a.sweep, a.field, keys, records)

        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        import numpy as np

        fig, summary = plot(a, header, keys, records, plt, np)
    except InputError as e:
        fail(str(e))
    out_dir = os.path.dirname(os.path.abspath(a.out))
    if not os.path.isdir(out_dir):
        fail(f"--out {a.out}: no folder {out_dir}")
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp)
    os.replace(tmp, a.out)
    if a.summary:
        with open(a.summary, "w", encoding="utf-8") as f:
            json.dump(summary, f, indent=1)
    counts = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in summary["outcomes"].items() if v)
    print(f"{NAME}: wrote {a.out}: {summary['points']} points ({counts}); {summary['field']} in "
          f"[{summary['min']:.6g}, {summary['max']:.6g}]" + (", constant within the noise floor "
                                                               f"{summary['floor']:.2g}" if summary["constant"] else ""))


if __name__ == "__main__":
    main()
