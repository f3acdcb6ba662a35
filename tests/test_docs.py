#!/usr/bin/python3
"""Every shell block of README.md and docs/GUIDE.md is run or listed (issue 17, "What must be shown").

    /usr/bin/python3 tests/test_docs.py BUILD/helisynth [--only README.md|docs/GUIDE.md] [-v]

How the documents mark their blocks (docs/GUIDE.md, section "Documentation tests", says the same):

- ```sh            runnable. With lines starting "$ " it is a transcript: each "$ CMD" (continued
                   on lines starting "> " after a trailing backslash) is run by bash, and the lines
                   up to the next "$ " are its expected output (stdout and stderr together). Without
                   "$ " lines the whole block is one bash script (set -e) that must exit 0.
- ```sh-norun      not run here (ssh hosts, a Slurm cluster, root set-up): checked with `bash -n`
                   only, and listed in EXEMPT below with the reason (both ways: an unlisted
                   sh-norun block and a listed block that no longer exists are failures).
- ```json file=F   written to F in the work folder before the blocks after it run (must parse).
- ```yaml          a CI recipe: parsed as YAML (python3-yaml, when installed) and every shell
                   command in it (`run:` steps, `script:` items) checked with `bash -n`
                   (```yaml ci-recipe blocks are also run by tests/test_package.py against a
                   package it builds).

Expected output, line by line (leading and trailing blanks ignored, a run of blanks matches any
run of blanks):
- a line "..." matches any number of output lines (also none), and "..." inside a line any text;
- a number matches a number within one unit of its last written digit ("0.4367" matches
  0.43665..0.43675 within 1e-4; "-8.68e+14" within 1e12); an integer must be equal;
- a last line "[exit N]" says the command exits N; without it the command must exit 0;
- every other character must be equal, and no output line may be left unmatched.

Each document runs in its own temporary folder, in document order (a block may use what an
earlier one wrote), holding copies of problems/, schemas/, scripts/, tests/data/,
tests/same_sweep.py and docs/sweep/*.json (so nothing is written into the repository), with
`helisynth` on PATH and `build/helisynth` both resolving to the binary under test.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOCS = ["README.md", "docs/GUIDE.md"]

# Blocks that cannot run here: (document, first line of the block, reason). Checked with bash -n.
EXEMPT = [
    ("README.md", "bash scripts/run-default.sh",
     "the set-up commands: they install Debian packages as root and run ctest, which runs this test"),
    ("docs/GUIDE.md", "parallel -S 4/host1,4/host2",
     "needs ssh hosts; tests/parallel_sweep.sh runs the same commands on ':' (this host)"),
    ("docs/GUIDE.md", "scripts/sweep-slurm.sh 16",
     "needs a Slurm cluster; tests/slurm_array_sweep.sh (label slurm) runs sweep-slurm.sh on a local one"),
    ("docs/GUIDE.md", "/usr/bin/python3 scripts/plot_envelope2d.py norm.jsonl polytopic.jsonl",
     "its inputs are two envelope studies the text describes, not files an earlier block wrote; "
     "tests/test_plots.py runs the script on real 'helisynth envelope' output"),
    ("docs/GUIDE.md", "/usr/bin/python3 scripts/plot_envelope.py",
     "about 600 LMI solves (a minute); tests/test_plots.py runs the script"),
]

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
failures = []


def fail(what):
    print("FAIL " + what)
    failures.append(what)


# ---------------------------------------------------------------- parsing the documents

class Block:
    def __init__(self, doc, line, info, lines, heading):
        self.doc, self.line, self.info, self.lines, self.heading = doc, line, info, lines, heading
        self.lang = info.split()[0] if info.split() else ""

    def where(self):
        return "%s:%d (%s)" % (self.doc, self.line, self.heading)

    def first(self):
        return next((l.strip() for l in self.lines if l.strip()), "")


def blocks_of(doc, text):
    out, heading, fence, start, info, body = [], "top", None, 0, "", []
    for n, line in enumerate(text.split("\n"), 1):
        if fence is None:
            m = re.match(r"^(```+|~~~+)\s*(.*)$", line)
            if m:
                fence, start, info, body = m.group(1), n, m.group(2).strip(), []
            elif line.startswith("#"):
                heading = line.lstrip("#").strip()
        elif line.strip() == fence:
            out.append(Block(doc, start, info, body, heading))
            fence = None
        else:
            body.append(line)
    if fence is not None:
        fail("%s:%d: unterminated code block" % (doc, start))
    return out


def transcript(block):
    """[(command, expected lines, expected exit code)] of a sh block with "$ " lines."""
    steps, i, lines = [], 0, block.lines
    while i < len(lines) and not lines[i].startswith("$ "):
        if lines[i].strip():
            fail("%s: text before the first '$ ' line: %r" % (block.where(), lines[i]))
        i += 1
    while i < len(lines):
        cmd = lines[i][2:]
        i += 1
        while cmd.endswith("\\") and i < len(lines) and lines[i].startswith("> "):
            cmd += "\n" + lines[i][2:]
            i += 1
        expected = []
        while i < len(lines) and not lines[i].startswith("$ "):
            expected.append(lines[i])
            i += 1
        while expected and not expected[-1].strip():
            expected.pop()
        code = 0
        if expected and re.fullmatch(r"\[exit \d+\]", expected[-1].strip()):
            code = int(expected.pop().strip()[6:-1])
        steps.append((cmd, expected, code))
    return steps


# ---------------------------------------------------------------- matching output

def tokens(expected_line):
    """An expected line as tokens: ('wild',), ('ws',), ('num', value, tol) or ('lit', text)."""
    out, s, i = [], expected_line.strip(), 0
    while i < len(s):
        if s.startswith("...", i):
            out.append(("wild",))
            i += 3
            continue
        if s[i].isspace():
            while i < len(s) and s[i].isspace():
                i += 1
            out.append(("ws",))
            continue
        m = NUMBER.match(s, i)
        prev = s[i - 1] if i else " "
        if m and not (prev.isalnum() or prev in "_") and not (s[i] in "+-" and i and prev.isalnum()):
            text = m.group(0)
            mant, _, exp = text.lower().partition("e")
            if "." in mant or exp:
                decimals = len(mant.split(".")[1]) if "." in mant else 0
                tol = 10.0 ** (int(exp or 0) - decimals)
            else:
                tol = 0.0
            out.append(("num", float(text), tol * (1 + 1e-9)))
            i = m.end()
            continue
        if out and out[-1][0] == "lit":
            out[-1] = ("lit", out[-1][1] + s[i])
        else:
            out.append(("lit", s[i]))
        i += 1
    return out


def line_matches(expected_line, actual_line):
    toks, a = tokens(expected_line), actual_line.strip()
    memo = {}

    def go(k, pos):
        key = (k, pos)
        if key in memo:
            return memo[key]
        if k == len(toks):
            r = pos == len(a)
        else:
            t = toks[k]
            if t[0] == "wild":
                r = any(go(k + 1, p) for p in range(pos, len(a) + 1))
            elif t[0] == "ws":
                e = pos
                while e < len(a) and a[e].isspace():
                    e += 1
                r = e > pos and go(k + 1, e)
            elif t[0] == "lit":
                r = a.startswith(t[1], pos) and go(k + 1, pos + len(t[1]))
            else:
                m = NUMBER.match(a, pos)
                r = bool(m) and abs(float(m.group(0)) - t[1]) <= t[2] and go(k + 1, m.end())
        memo[key] = r
        return r

    return go(0, 0)


def lines_match(expected, actual):
    memo = {}

    def go(i, j):
        if (i, j) in memo:
            return memo[(i, j)]
        if i == len(expected):
            r = j == len(actual)
        elif expected[i].strip() == "...":
            r = any(go(i + 1, k) for k in range(j, len(actual) + 1))
        else:
            r = j < len(actual) and line_matches(expected[i], actual[j]) and go(i + 1, j + 1)
        memo[(i, j)] = r
        return r

    return go(0, 0)


def selftest():
    """The matcher on hand-made cases, so that a run of the documents cannot pass vacuously."""
    cases = [
        (["t* = -0.670445"], ["t* = -0.670445"], True),
        (["t* = -0.670445"], ["t* = -0.670446"], True),          # one unit of the last digit
        (["t* = -0.670445"], ["t* = -0.670447"], False),         # two units
        (["t* = -0.6704"], ["t* = -0.670445"], True),            # fewer digits, looser
        (["t* = -0.67"], ["t* = -0.69"], False),
        (["19 solves"], ["20 solves"], False),                   # integers are exact
        (["radius 1e+09"], ["radius 1e+09"], True),
        (["M2 = 0.0115"], ["M2 = 0.0115038"], True),
        (["L1 = 0.98 I"], ["L1 =  0.98   I"], True),             # blank runs
        (["a", "...", "d"], ["a", "b", "c", "d"], True),
        (["a", "...", "d"], ["a", "d"], True),
        (["a", "d"], ["a", "b", "d"], False),                    # no line left unmatched
        (["solver: ... ms"], ["solver: 11 steps, 31.5 ms"], True),
        (["x2 stayed"], ["x2hat stayed"], False),
        (["lmi.M1 = 0.02"], ["lmi.M1 = 0.0205811"], True),
        (["lmi.M1 = 0.02"], ["lmi.M2 = 0.0205811"], False),      # digits after letters are text
        (["[0.43374, 0.371777]"], ["[0.43374, 0.371777]"], True),
        (["s = 1.2"], ["s = 1.2 (feasible)"], False),
        (["VALID     a.json"], ["VALID a.json"], True),
        ([], ["output"], False),
    ]
    for expected, actual, want in cases:
        if lines_match(expected, actual) != want:
            fail("selftest: %r against %r should be %s" % (expected, actual, want))
    b = Block("x.md", 1, "sh", ["$ helisynth synth p.json \\", "> -o c.json", "line", "[exit 1]",
                                 "$ echo", ""], "h")
    steps = transcript(b)
    if steps != [("helisynth synth p.json \\\n-o c.json", ["line"], 1), ("echo", [], 0)]:
        fail("selftest: transcript parsing gave %r" % (steps,))
    print("selftest: %d matcher cases, transcript parsing" % len(cases))


# ---------------------------------------------------------------- running

def workdir(binary):
    work = tempfile.mkdtemp(prefix="helisynth-docs-")
    for sub in ("problems", "schemas", "scripts", os.path.join("tests", "data")):
        shutil.copytree(os.path.join(ROOT, sub), os.path.join(work, sub))
    shutil.copy(os.path.join(ROOT, "tests", "same_sweep.py"), os.path.join(work, "tests"))
    os.makedirs(os.path.join(work, "docs", "sweep"))
    for f in os.listdir(os.path.join(ROOT, "docs", "sweep")):
        if f.endswith(".json"):
            shutil.copy(os.path.join(ROOT, "docs", "sweep", f), os.path.join(work, "docs", "sweep"))
    for d in ("bin", "build"):
        os.makedirs(os.path.join(work, ".tool", d) if d == "bin" else os.path.join(work, d))
    os.symlink(binary, os.path.join(work, ".tool", "bin", "helisynth"))
    os.symlink(binary, os.path.join(work, "build", "helisynth"))
    env = dict(os.environ)
    env["PATH"] = os.path.join(work, ".tool", "bin") + os.pathsep + env.get("PATH", "")
    env["MPLCONFIGDIR"] = os.path.join(work, ".tool", "matplotlib")
    env["HOME"] = os.path.join(work, ".tool")
    return work, env


def bash(script, cwd, env, timeout=300):
    return subprocess.run(["bash", "-c", script], cwd=cwd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout, check=False)


def syntax_ok(script, where):
    r = subprocess.run(["bash", "-n"], input=script, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        fail("%s: bash -n: %s" % (where, r.stderr.strip()))
    return r.returncode == 0


def ci_commands(doc):
    """The shell commands of a GitHub Actions or GitLab CI document."""
    cmds = []
    if not isinstance(doc, dict):
        return cmds
    for job in (doc.get("jobs") or {}).values():           # GitHub: jobs.X.steps[].run
        for step in (job or {}).get("steps", []):
            if isinstance(step, dict) and "run" in step:
                cmds.append(step["run"])
    for key, job in doc.items():                              # GitLab: X.script[]
        if isinstance(job, dict) and key != "jobs":
            for k in ("before_script", "script", "after_script"):
                cmds.extend(job.get(k) or [])
    return cmds


def run_doc(name, binary, verbose):
    path = os.path.join(ROOT, name)
    with open(path, encoding="utf-8") as f:
        blocks = blocks_of(name, f.read())
    work, env = workdir(binary)
    counts = {"transcript": 0, "script": 0, "commands": 0, "exempt": 0, "file": 0, "yaml": 0}
    exempt = {(d, first): why for d, first, why in EXEMPT if d == name}
    used = set()
    t_doc = time.time()
    try:
        import yaml  # noqa: F401
    except ImportError:
        yaml = None
    for b in blocks:
        listed = next((k for k in exempt if k[1] and b.first().startswith(k[1])), None)
        if b.lang in ("sh", "sh-norun") and listed:
            used.add(listed)
            counts["exempt"] += 1
            text = "\n".join(l[2:] if l.startswith(("$ ", "> ")) else l for l in b.lines)
            syntax_ok(text, b.where())
            continue
        if b.lang == "sh-norun":
            fail("%s: an sh-norun block that EXEMPT in tests/test_docs.py does not list: %r"
                 % (b.where(), b.first()))
            continue
        if b.lang == "json" and b.info.split()[1:2] and b.info.split()[1].startswith("file="):
            fname = b.info.split()[1][5:]
            text = "\n".join(b.lines) + "\n"
            try:
                json.loads(text)
            except ValueError as e:
                fail("%s: %s is not JSON: %s" % (b.where(), fname, e))
            with open(os.path.join(work, fname), "w", encoding="utf-8") as f:
                f.write(text)
            counts["file"] += 1
            continue
        if b.lang == "yaml":
            counts["yaml"] += 1
            if yaml is None:
                print("SKIP %s: no python3-yaml to parse the CI recipe" % b.where())
                continue
            try:
                doc = yaml.safe_load("\n".join(b.lines))
            except yaml.YAMLError as e:
                fail("%s: not YAML: %s" % (b.where(), e))
                continue
            cmds = ci_commands(doc)
            if not cmds:
                fail("%s: a YAML block with no run: or script: commands" % b.where())
            for c in cmds:
                syntax_ok(c, b.where())
            continue
        if b.lang != "sh":
            continue
        t0 = time.time()
        steps = transcript(b) if any(l.startswith("$ ") for l in b.lines) else None
        if steps is None:
            counts["script"] += 1
            r = bash("set -e\n" + "\n".join(b.lines), work, env)
            if r.returncode != 0:
                fail("%s: the block exited %d:\n%s\n--- output:\n%s"
                     % (b.where(), r.returncode, "\n".join(b.lines), r.stdout[-3000:]))
        else:
            counts["transcript"] += 1
            for cmd, expected, code in steps:
                counts["commands"] += 1
                r = bash(cmd, work, env)
                actual = [l.rstrip() for l in r.stdout.rstrip("\n").split("\n")] if r.stdout.strip() else []
                if r.returncode != code or not lines_match(expected, actual):
                    fail("%s: $ %s\n--- expected (exit %d):\n%s\n--- actual (exit %d):\n%s"
                         % (b.where(), cmd, code, "\n".join(expected), r.returncode, "\n".join(actual)))
        if verbose:
            print("  ran %s in %.1f s" % (b.where(), time.time() - t0))
    for k in exempt:
        if k not in used:
            fail("%s: EXEMPT lists a block starting %r that the document no longer has" % (name, k[1]))
    print("%s: %d transcripts (%d commands), %d scripts, %d files, %d CI recipes, %d exempt; %.1f s"
          % (name, counts["transcript"], counts["commands"], counts["script"], counts["file"],
             counts["yaml"], counts["exempt"], time.time() - t_doc))
    shutil.rmtree(work, ignore_errors=True)
    return counts


def main():
    args = sys.argv[1:]
    verbose = "-v" in args
    args = [a for a in args if a != "-v"]
    only = None
    if "--only" in args:
        k = args.index("--only")
        only = args[k + 1]
        del args[k:k + 2]
    if len(args) != 1 or not os.access(args[0], os.X_OK):
        print("usage: test_docs.py BUILD/helisynth [--only DOC] [-v]", file=sys.stderr)
        return 2
    binary = os.path.abspath(args[0])
    selftest()
    for name in DOCS:
        if only and name != only:
            continue
        counts = run_doc(name, binary, verbose)
        if counts["transcript"] == 0:
            fail("%s: no transcript block was found (the marking or the parser broke)" % name)
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    print("all documented commands matched")
    return 0


if __name__ == "__main__":
    sys.exit(main())
