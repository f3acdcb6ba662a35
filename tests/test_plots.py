#!/usr/bin/python3
"""The plotting scripts on the tool's own output (issue 17 item 5).

    /usr/bin/python3 tests/test_plots.py BUILD/helisynth

Makes a small sweep (CSV and JSON Lines, with replay failures and infeasible points), a k1 x k2
sweep (t* constant up to solver noise: k1 and k2 do not enter LMI (31)), a short simulate --csv
run of each law, and runs scripts/plot_sweep.py, plot.py, plot_envelope.py and plot_envelope2d.py
on them in a temporary folder. Checks exit codes, error texts, that every PNG exists and is not
blank, and compares what each script says it drew with values the test computes itself from the
raw records, the problem file or by hand (the fixture's areas).
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile

# Everything the test and the scripts write goes to one temporary folder, matplotlib's font cache too.
TMP = tempfile.mkdtemp(prefix="helisynth-plots-")
os.environ["MPLCONFIGDIR"] = os.path.join(TMP, "matplotlib")

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPTS = os.path.join(ROOT, "scripts")
PROBLEM = os.path.join(ROOT, "problems", "certified.json")
FIXTURES = os.path.join(ROOT, "tests", "data", "plots")
PY = sys.executable
failures = []


def check(condition, what):
    print(("PASS " if condition else "FAIL ") + what)
    if not condition:
        failures.append(what)
    return condition


def run(cmd, timeout=300):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)


def script(name, *args):
    return run([PY, os.path.join(SCRIPTS, name), *args])


def not_blank(path):
    """The PNG exists, and is a picture: grey levels vary and >= 1% of it is not background."""
    if not os.path.isfile(path):
        return False
    img = mpimg.imread(path)[:, :, :3]
    grey = img.mean(axis=2)
    return float(grey.var()) > 1e-3 and float((grey < 0.95).mean()) > 0.01


def pure_red(path):
    """Pixels of matplotlib's "r" (1, 0, 0), which the tab:red of the cycle (0.84, 0.15, 0.16) is not."""
    img = mpimg.imread(path)[:, :, :3]
    return int(((img[:, :, 0] > 0.95) & (img[:, :, 1] < 0.3) & (img[:, :, 2] < 0.3)).sum())


def pixels_near(path, rgb, tol=0.06):
    img = mpimg.imread(path)[:, :, :3]
    return int((np.abs(img - np.array(rgb)).max(axis=2) < tol).sum())


def dominant_share(path):
    """Share of the most common colour among the coloured (non-grey) pixels of a PNG."""
    img = (mpimg.imread(path)[:, :, :3] * 255).round().astype(int)
    flat = img.reshape(-1, 3)
    coloured = flat[(flat.max(axis=1) - flat.min(axis=1)) > 30]
    if len(coloured) == 0:
        return 0.0
    _, counts = np.unique(coloured, axis=0, return_counts=True)
    return float(counts.max() / counts.sum())


def raw_records(jsonl):
    with open(jsonl, encoding="utf-8") as f:
        lines = [json.loads(x) for x in f if x.strip()]
    return lines[1:]


def expected_outcomes(records):
    """Counts per outcome, straight from the JSON records (not through the script's reading)."""
    n = {"feasible": 0, "replay_failed": 0, "infeasible": 0, "inaccurate": 0, "error": 0}
    for r in records:
        if r["status"] == "feasible":
            failed = r.get("replay") is not None and not r["replay"]["constraints_held"]
            n["replay_failed" if failed else "feasible"] += 1
        elif r["status"] in ("infeasible", "inaccurate"):
            n[r["status"]] += 1
        else:
            n["error"] += 1
    return n


def summary_of(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def test_plot_sweep(binary, tmp):
    a_jsonl, a_csv = os.path.join(tmp, "a.jsonl"), os.path.join(tmp, "a.csv")
    vary = ["--vary", "lmi.lipschitz.rates=0.3:0.6:4", "--vary", "controller.k1=1:4:4", "--replay", "-j", "2"]
    for out in (a_jsonl, a_csv):
        r = run([binary, "sweep", PROBLEM, *vary, "-o", out])
        check(r.returncode == 0, f"sweep -o {os.path.basename(out)} exits 0 ({r.stderr.strip()[:200]})")
    records = raw_records(a_jsonl)
    want = expected_outcomes(records)
    check(want["replay_failed"] > 0 and want["feasible"] > 0 and want["infeasible"] > 0,
          f"the sweep has feasible, replay-failed and infeasible points {want}")
    ts = [r["t"] for r in records]

    # The CSV with '#' comment lines in front, as a user (or a later helisynth) may write it.
    commented = os.path.join(tmp, "a-commented.csv")
    with open(a_csv, encoding="utf-8") as f, open(commented, "w", encoding="utf-8") as g:
        g.write("# helisynth sweep, certified.json\n# second comment line\n" + f.read())

    for name, src in (("jsonl", a_jsonl), ("csv", a_csv), ("commented csv", commented)):
        png, summ = os.path.join(tmp, f"a-{name.replace(' ', '-')}.png"), os.path.join(tmp, f"a-{name}.json")
        r = script("plot_sweep.py", src, "--x", "controller.k1", "--y", "lmi.lipschitz.rates",
                   "--out", png, "--summary", summ)
        check(r.returncode == 0, f"plot_sweep.py on the sweep's {name} exits 0 ({r.stderr.strip()[:300]})")
        check(not_blank(png), f"plot_sweep.py {name}: PNG exists and is not blank")
        if r.returncode != 0:
            continue
        s = summary_of(summ)
        check(s["outcomes"] == want, f"{name}: outcomes {s['outcomes']} == counted from the records {want}")
        check(s["min"] == min(ts) and s["max"] == max(ts), f"{name}: t range [{s['min']}, {s['max']}] "
              f"== records' [{min(ts)}, {max(ts)}]")
        floor = 1e-8 * max([1.0] + [abs(t) for t in ts])
        spacing = np.diff(s["levels"]).min() if s["levels"] else 0
        check(not s["constant"] and spacing >= floor * (1 - 1e-12),
              f"{name}: t* varies, levels {spacing:.3g} apart >= the gap floor {floor:.3g}")
    # The replay-failure marker is drawn: red triangles.
    check(pure_red(os.path.join(tmp, "a-jsonl.png")) > 20,
          "plot_sweep.py: the replay-failed markers (red) are drawn")

    # 1-key plots (a line per value of the other key).
    png = os.path.join(tmp, "a-1d.png")
    r = script("plot_sweep.py", a_csv, "--x", "controller.k1", "--out", png)
    check(r.returncode == 0 and not_blank(png), "plot_sweep.py --x only: exit 0, PNG not blank")

    # A dotted, indexed field that exists.
    png, summ = os.path.join(tmp, "a-rate.png"), os.path.join(tmp, "a-rate.json")
    r = script("plot_sweep.py", a_jsonl, "--x", "controller.k1", "--y", "lmi.lipschitz.rates",
               "--field", "replay.max_rate_ratio.0", "--out", png, "--summary", summ)
    check(r.returncode == 0 and not_blank(png), f"--field replay.max_rate_ratio.0: exit 0, PNG not blank "
          f"({r.stderr.strip()[:200]})")
    ratios = [x["replay"]["max_rate_ratio"][0] for x in records if x.get("replay")]
    if r.returncode == 0:
        s = summary_of(summ)
        check((s["min"], s["max"]) == (min(ratios), max(ratios)),
              f"replay.max_rate_ratio.0 range {s['min']}, {s['max']} == the records' {min(ratios)}, {max(ratios)}")

    # Refusals: exit 2, one line naming the problem, no PNG.
    for args, texts in (
            (["--field", "nonsense"], ["--field nonsense", "no such field", "available:", "t,",
                                       "replay.max_rate_ratio.0"]),
            (["--field", "replay.max_rate_ratio.5"], ["no such field", "replay.max_rate_ratio.2"]),
            (["--field", "replay.max_rate_ratio"], ["replay.max_rate_ratio.0", "replay.max_rate_ratio.2"]),
            (["--field", "status"], ["--field status", "not numeric"]),
            (["--y", "lmi.M2"], ["--y lmi.M2", "does not vary", "controller.k1"])):
        png = os.path.join(tmp, "refused.png")
        base = ["--x", "controller.k1"] + ([] if "--y" in args else ["--y", "lmi.lipschitz.rates"])
        r = script("plot_sweep.py", a_jsonl, *base, *args, "--out", png)
        err = r.stderr.strip()
        check(r.returncode == 2 and all(t in err for t in texts) and len(err.splitlines()) == 1
              and not os.path.exists(png), f"plot_sweep.py {' '.join(args)}: exit 2, one line with {texts} "
              f"(got {r.returncode}: {err[:160]})")

    # Broken and incomplete files.
    with open(a_jsonl, encoding="utf-8") as f:
        lines = f.read().splitlines()
    cases = {"truncated.jsonl": lines[:3] + [lines[3][:40]] + lines[4:],  # a record cut short
             "short.jsonl": lines[:-1],                                   # one record missing
             "noheader.jsonl": lines[1:]}
    for name, content in cases.items():
        path = os.path.join(tmp, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(content) + "\n")
        r = script("plot_sweep.py", path, "--x", "controller.k1", "--out", os.path.join(tmp, "x.png"))
        check(r.returncode == 2 and name in r.stderr and "Traceback" not in r.stderr,
              f"plot_sweep.py {name}: exit 2 naming the file ({r.stderr.strip()[:160]})")
    r = script("plot_sweep.py", os.path.join(tmp, "absent.csv"), "--x", "k", "--out", os.path.join(tmp, "x.png"))
    check(r.returncode == 2 and "cannot read" in r.stderr, "plot_sweep.py on a missing file: exit 2")

    # A key whose values are words, not numbers.
    words = os.path.join(tmp, "words.jsonl")
    r = run([binary, "sweep", PROBLEM, "--vary", "lmi.layout=corrected,as-printed", "-j", "2", "-o", words])
    r = script("plot_sweep.py", words, "--x", "lmi.layout", "--out", os.path.join(tmp, "words.png"))
    check(r.returncode == 2 and "--x lmi.layout: not a number" in r.stderr,
          f"plot_sweep.py --x of a word-valued key: exit 2 ({r.stderr.strip()[:160]})")

    # k1 x k2: neither enters LMI (31), so t* is one number and its spread is solver noise.
    b_csv = os.path.join(tmp, "b.csv")
    r = run([binary, "sweep", PROBLEM, "--vary", "controller.k1=1:3:3", "--vary", "controller.k2=1:2:3",
             "-j", "2", "-o", b_csv])
    check(r.returncode == 0, "k1 x k2 sweep exits 0")
    with open(b_csv, encoding="utf-8") as f:
        rows = [line for line in f if line.strip() and not line.startswith("#")]  # the sweep's '# {header}' line
        head = rows[0].strip().split(",")
        tb = [float(line.split(",")[head.index("t")]) for line in rows[1:]]
    floor = 1e-8 * max([1.0] + [abs(t) for t in tb])  # sweep --gap-tol's default times max(1, |t|)
    check(0 < max(tb) - min(tb) < floor, f"k1 x k2: t* spread {max(tb) - min(tb):.3g} is below the gap "
          f"floor {floor:.3g} (and not zero: there is noise to hide)")
    png, summ = os.path.join(tmp, "b.png"), os.path.join(tmp, "b.json")
    r = script("plot_sweep.py", b_csv, "--x", "controller.k1", "--y", "controller.k2", "--out", png,
               "--summary", summ)
    check(r.returncode == 0 and not_blank(png), "plot_sweep.py k1 x k2: exit 0, PNG not blank")
    if r.returncode == 0:
        s = summary_of(summ)
        check(s["constant"] and s["levels"] is None and abs(s["floor"] - floor) <= 1e-15,
              f"k1 x k2: drawn as constant, floor {s['floor']:.3g} == {floor:.3g}")
        check("constant" in r.stdout, "k1 x k2: the script says t* is constant")
    noisy = os.path.join(tmp, "b-floor0.png")
    r = script("plot_sweep.py", b_csv, "--x", "controller.k1", "--y", "controller.k2", "--floor", "0",
               "--out", noisy)
    share_flat, share_noisy = dominant_share(png), dominant_share(noisy)
    check(r.returncode == 0 and share_flat > 0.9 and share_noisy < 0.6,
          f"one colour under the gap floor (share {share_flat:.2f}), a pattern with --floor 0 "
          f"(share {share_noisy:.2f})")


def test_plot_trajectory(binary, tmp):
    with open(PROBLEM, encoding="utf-8") as f:
        doc = json.load(f)
    doc["scenario"]["horizon"] = 4  # a short run: 801 rows at step 0.005
    doc["scenario"]["step"] = 0.005
    problem = os.path.join(tmp, "short.json")
    with open(problem, "w", encoding="utf-8") as f:
        json.dump(doc, f)
    cert = os.path.join(tmp, "short.cert.json")
    r = run([binary, "synth", problem, "-o", cert, "-q"])
    check(r.returncode == 0, f"synth exits 0 ({r.stderr.strip()[:200]})")
    csvs = {}
    for law in ("blf", "quadratic"):
        csvs[law] = os.path.join(tmp, f"{law}.csv")
        r = run([binary, "simulate", problem, "--cert", cert, "--law", law, "--csv", csvs[law]])
        check(r.returncode == 0, f"simulate --law {law} --csv exits 0")

    out = os.path.join(tmp, "figs")
    r = script("plot.py", csvs["blf"], "--compare", csvs["quadratic"], "--cert", cert, "--out", out)
    check(r.returncode == 0, f"plot.py --compare --cert exits 0 ({r.stderr.strip()[:300]})")
    names = ["fig1_outputs", "fig2_velocities", "fig3_estimation_errors", "fig4_inputs",
             "fig5_tracking_errors", "fig6_velocity_comparison", "fig7_velocity_errors"]
    for n in names:
        check(not_blank(os.path.join(out, n + ".png")), f"plot.py: {n}.png exists and is not blank")
    box = doc["lmi"]["lipschitz"]["rates"]
    check(f"rate box {box}" in r.stdout, f"plot.py takes the rate box {box} from the certificate")
    # The rate box (tab:red dashed) on the p, q, r panels; without a certificate it is not drawn.
    tab_red = (0.839, 0.153, 0.157)
    with_box = pixels_near(os.path.join(out, "fig2_velocities.png"), tab_red)
    bare = os.path.join(tmp, "figs-bare")
    r = script("plot.py", csvs["blf"], "--out", bare)
    without = pixels_near(os.path.join(bare, "fig2_velocities.png"), tab_red)
    check(r.returncode == 0 and with_box > 500 and without < 50,
          f"fig2: rate-box pixels {with_box} with --cert, {without} without")
    # The kb2 bounds (pure red dotted) on Figure 7.
    kb2_red = pure_red(os.path.join(out, "fig7_velocity_errors.png"))
    check(kb2_red > 500 and pure_red(os.path.join(out, "fig3_estimation_errors.png")) == 0,
          f"fig7: the +-kb2 bounds (red dotted) are drawn ({kb2_red} pixels; none in fig3)")
    # Its peak |e2_v| matches simulate's max |e2|/kb2 * kb2 (a second route to the same number).
    r_json = run([binary, "simulate", problem, "--cert", cert, "--json"])
    if r_json.returncode == 0:
        summ = json.loads(r_json.stdout)
        data = np.loadtxt(csvs["blf"], delimiter=",", skiprows=1)
        with open(csvs["blf"], encoding="utf-8") as f:
            head = f.readline().strip().split(",")
        e2v = np.abs(data[:, head.index("e2_v")]).max() / doc["controller"]["kb2"][0]
        ratio = (summ.get("summary") or summ).get("max_e2_ratio", [None])[0]
        check(ratio is not None and e2v <= ratio + 1e-12 and e2v >= ratio * (1 - 1e-3),
              f"the CSV's e2_v peak / kb2 {e2v:.6f} == simulate's max |e2|/kb2 {ratio} (to the sampling)")

    # A problem without a rate box: said, nothing drawn. Bad inputs: exit 2.
    r = script("plot.py", csvs["blf"], "--problem", os.path.join(ROOT, "problems", "aerospace2023.json"),
               "--out", os.path.join(tmp, "figs-nobox"))
    check(r.returncode == 0 and "no rate box" in r.stdout, "plot.py --problem without lmi.lipschitz: exit 0, says so")
    r = script("plot.py", os.path.join(tmp, "a.csv"), "--out", os.path.join(tmp, "figs-bad"))
    check(r.returncode == 2 and "a.csv" in r.stderr and "Traceback" not in r.stderr,
          f"plot.py on a sweep CSV: exit 2 ({r.stderr.strip()[:160]})")
    r = script("plot.py", csvs["blf"], "--cert", os.path.join(tmp, "a.csv"), "--out", os.path.join(tmp, "figs-bad"))
    check(r.returncode == 2 and "--cert" in r.stderr, "plot.py --cert NOT-JSON: exit 2")


def test_plot_envelope(binary, tmp):
    png, js = os.path.join(tmp, "envelope.png"), os.path.join(tmp, "envelope.json")
    r = script("plot_envelope.py", "--binary", binary, "--rays", "1", "--out", png, "--json", js)
    check(r.returncode == 0 and not_blank(png), f"plot_envelope.py --rays 1: exit 0, PNG not blank "
          f"({r.stderr.strip()[:200]})")
    if r.returncode == 0:
        res = summary_of(js)
        # problems/certified.json's description (cvxopt): feasible only for M2 < 0.0500, a uniform
        # box of at most 0.458 rad/s.
        check(0.452 < res["uniform"] < 0.4585 and 0.0490 < res["M2_star"] < 0.0500,
              f"uniform frontier {res['uniform']:.4f} rad/s, M2* {res['M2_star']:.5f} agree with cvxopt's "
              "0.458 and 0.0500")


    r = script("plot_envelope.py", "--binary", binary, "--problem", os.path.join(ROOT, "problems", "aerospace2023.json"),
               "--out", os.path.join(tmp, "env-bad.png"))
    check(r.returncode == 2 and "lmi.lipschitz.rates" in r.stderr and not os.path.exists(os.path.join(tmp, "env-bad.png")),
          "plot_envelope.py on a problem without a rate box: exit 2 naming lmi.lipschitz.rates")


def test_plot_envelope2d(tmp):
    norm = os.path.join(FIXTURES, "envelope2d_norm.jsonl")
    poly = os.path.join(FIXTURES, "envelope2d_polytopic.jsonl")
    png, summ = os.path.join(tmp, "env2d.png"), os.path.join(tmp, "env2d.json")
    r = script("plot_envelope2d.py", norm, poly, "--label", "norm", "--label", "polytopic", "--out", png,
               "--summary", summ)
    check(r.returncode == 0 and not_blank(png), f"plot_envelope2d.py: exit 0, PNG not blank ({r.stderr.strip()[:200]})")
    if r.returncode == 0:
        s = summary_of(summ)
        # By hand from the fixtures: the staircase sum of (s_i - s_{i-1}) * a_lo(s_i), s_0 = 0:
        # norm 0.5*0.8 + 0.5*0.6 + 0.5*0.3 + 0.5*0 = 0.85; polytopic 0.5*(0.9+0.75+0.5+0.2+0) = 1.175.
        check(abs(s[0]["area"] - 0.85) < 1e-12 and abs(s[1]["area"] - 1.175) < 1e-12,
              f"areas {s[0]['area']}, {s[1]['area']} == 0.85, 1.175 by hand")
        check((s[0]["certifiable"], s[0]["none"], s[1]["certifiable"], s[1]["none"]) == (3, 1, 4, 1),
              "certifiable / none counts 3+1 and 4+1 as in the fixtures")
        check(s[0]["base_attitude"] is not None and np.allclose(s[0]["base_attitude"], [0.3, 0.2]),
              f"base attitude {s[0]['base_attitude']} == [0.3, 0.2]")
        # Both curves drawn: their colours C0 and C1 are in the picture.
        check(pixels_near(png, (0.122, 0.467, 0.706)) > 100 and pixels_near(png, (1.0, 0.498, 0.055)) > 100,
              "both files' curves are drawn")
    with open(norm, encoding="utf-8") as f:
        lines = f.read().splitlines()
    bad = {
        "missing.jsonl": (lines[:2] + [json.dumps({k: v for k, v in json.loads(lines[2]).items() if k != "attitude"})],
                          ":3: no 'attitude'"),
        "tlo.jsonl": (lines[:2] + [lines[2].replace('"t_lo": -0.015', '"t_lo": 0.015')], "t_lo"),
        "notjson.jsonl": (lines[:2] + ["{"], ":3: not JSON"),
        "hi_below.jsonl": (lines[:2] + [lines[2].replace('"attitude_scale_hi": 0.65', '"attitude_scale_hi": 0.5')],
                           "attitude_scale_hi"),
    }
    for name, (content, text) in bad.items():
        path = os.path.join(tmp, name)
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(content) + "\n")
        out = os.path.join(tmp, "bad2d.png")
        r = script("plot_envelope2d.py", path, "--out", out)
        check(r.returncode == 2 and text in r.stderr and not os.path.exists(out),
              f"plot_envelope2d.py {name}: exit 2 with '{text}' ({r.stderr.strip()[:160]})")
    r = script("plot_envelope2d.py", norm, poly, "--label", "one", "--out", os.path.join(tmp, "bad2d.png"))
    check(r.returncode == 2 and "--label" in r.stderr, "plot_envelope2d.py: 1 label for 2 files: exit 2")


def test_envelope2d_real(binary, tmp):
    """plot_envelope2d.py on `helisynth envelope` output, when the binary has that subcommand."""
    listed = any(line.split()[:1] == ["envelope"] for line in run([binary, "--help"]).stdout.splitlines())
    if not listed:
        print("SKIP plot_envelope2d.py on `helisynth envelope` output: this binary has no envelope subcommand")
        return
    with open(PROBLEM, encoding="utf-8") as f:
        doc = json.load(f)
    # The sound form (an attitude box), norm rate bound: 8 multipliers, eps7 and eps8 free.
    doc["lmi"]["lipschitz"]["attitude"] = [0.3, 0.2]
    doc["lmi"]["epsilon"] = doc["lmi"]["epsilon"] + [{"min": 0.01, "max": 1000}] * 2
    problem = os.path.join(tmp, "sound.json")
    with open(problem, "w", encoding="utf-8") as f:
        json.dump(doc, f)
    out = os.path.join(tmp, "envelope.jsonl")
    r = run([binary, "envelope", problem, "--rates", "0.5:1.5:3", "-o", out])
    if not check(r.returncode == 0, f"helisynth envelope exits 0 ({r.stderr.strip()[:300]})"):
        return
    with open(out, encoding="utf-8") as f:
        records = [json.loads(x) for x in f if x.strip() and not x.startswith("#")]
    records = sorted((x for x in records if "rates_scale" in x), key=lambda x: x["rates_scale"])
    area, prev = 0.0, 0.0
    for x in records:
        area += (x["rates_scale"] - prev) * (x["attitude_scale_lo"] or 0.0)
        prev = x["rates_scale"]
    png, summ = os.path.join(tmp, "envelope2d-real.png"), os.path.join(tmp, "envelope2d-real.json")
    r = script("plot_envelope2d.py", out, "--label", "norm (sound form)", "--out", png, "--summary", summ)
    check(r.returncode == 0 and not_blank(png), f"plot_envelope2d.py on envelope output: exit 0, PNG not blank "
          f"({r.stderr.strip()[:200]})")
    if r.returncode == 0:
        s = summary_of(summ)[0]
        check(s["records"] == len(records) == 3 and abs(s["area"] - area) <= 1e-12 * max(1.0, area),
              f"envelope: {s['records']} rate scales, area {s['area']:.6g} == {area:.6g} from the records")


def test_plot_campaign(binary, tmp):
    """A campaign with violations (h(0) below hd - kb1_h: Assumption 1 fails) and its worst case."""
    with open(os.path.join(ROOT, "problems", "paper-gains-replay.json")) as f:
        doc = json.load(f)
    doc["scenario"].update({"horizon": 2, "step": 0.01, "initial_state": [5.5, 0, 0, 0, 0, 0, 0, 0]})
    doc["scenario"]["reference"][1:] = [{}, {}, {}]
    problem = os.path.join(tmp, "campaign-problem.json")
    with open(problem, "w") as f:
        json.dump(doc, f)
    jsonl = os.path.join(tmp, "campaign.jsonl")
    box = ["--uncertain", "scenario.initial_state.0=4.6:5.4", "--seed", "22"]
    r = run([binary, "clear", problem, *box, "--samples", "8", "-q", "-o", jsonl])
    check(r.returncode == 1, f"clear with violations exits 1 (got {r.returncode}: {r.stderr.strip()})")
    worst = os.path.join(tmp, "campaign-worst.json")
    r = run([binary, "clear", problem, *box, "--worst-case", "direct-l", "--evals", "20", "-q", "-o", worst])
    csv_path = os.path.join(tmp, "campaign-worst.csv")
    run([binary, "simulate", worst, "--csv", csv_path, "-q"])
    out = os.path.join(tmp, "campaign-plots")
    os.makedirs(out, exist_ok=True)
    r = script("plot_campaign.py", jsonl, "--worst", csv_path, "--out", out)
    check(r.returncode == 0, f"plot_campaign.py exits 0 ({r.stderr.strip()})")
    records = raw_records(jsonl)
    finite = [x["worst_ratio"] for x in records if x["worst_ratio"] is not None]
    above = sum(1 for v in finite if v >= 1)
    # Hand count: h0 <= 5 is |e1_h(0)| >= kb1_h = 1.
    hand = sum(1 for x in records if x["values"]["scenario.initial_state.0"] <= 5.0)
    check(above == hand > 0, f"campaign: {above} ratios >= 1, {hand} samples with h0 <= 5")
    check(f"{len(finite)} finite ratios, {above} >= 1, {len(records) - len(finite)} infinite" in r.stdout,
          f"plot_campaign.py says what it drew: {r.stdout.strip()}")
    for name in ("campaign-histogram.png", "campaign-worst.png"):
        check(not_blank(os.path.join(out, name)), f"{name} is a picture")
    r = script("plot_campaign.py", problem)
    check(r.returncode == 2 and "campaign header" in r.stderr, "plot_campaign.py refuses a file that is not a campaign")


def main():
    if len(sys.argv) != 2 or not os.access(sys.argv[1], os.X_OK):
        print("usage: test_plots.py PATH/TO/helisynth", file=sys.stderr)
        shutil.rmtree(TMP, ignore_errors=True)
        return 2
    tmp = TMP
    binary = os.path.join(tmp, "helisynth")
    shutil.copy2(sys.argv[1], binary)  # a stable copy while the build tree may change
    try:
        test_plot_sweep(binary, tmp)
        test_plot_trajectory(binary, tmp)
        test_plot_envelope(binary, tmp)
        test_plot_envelope2d(tmp)
        test_envelope2d_real(binary, tmp)
        test_plot_campaign(binary, tmp)
    finally:
        if failures:
            print(f"{len(failures)} FAILED; files kept in {tmp}")
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
