#!/usr/bin/python3
"""The static and the dynamic helisynth give the same answers (issue 18 item 1).

    /usr/bin/python3 tests/static_same_answers.py STATIC_BINARY DYNAMIC_BINARY [PROBLEM...]

For every problem (default: problems/*.json) both binaries run `synth PROBLEM -o CERT` (with the
replay) in a temporary folder; their exit codes must be equal, and so must their certificates in
every field but solver.seconds (the wall time of the solve). The comparison is of the parsed JSON
values, field by field, so that a difference is reported by its JSON path; the certificate texts
are also compared with solver.seconds blanked, so that the bytes agree as well.
"""
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECONDS = re.compile(r'("seconds":\s*)[-+0-9.eE]+')


def differences(a, b, path=""):
    if type(a) is not type(b):
        return ["%s: %r against %r" % (path or "/", a, b)]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append("%s/%s: present in one certificate only" % (path, k))
            else:
                out += differences(a[k], b[k], "%s/%s" % (path, k))
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return ["%s: %d against %d elements" % (path, len(a), len(b))]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, "%s/%d" % (path, i))
        return out
    return [] if a == b else ["%s: %r against %r" % (path, a, b)]


def synth(exe, problem, out):
    p = subprocess.run([exe, "synth", problem, "-o", out], capture_output=True, text=True, timeout=600)
    return p.returncode


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    static, dynamic = argv[1], argv[2]
    problems = argv[3:] or sorted(glob.glob(os.path.join(ROOT, "problems", "*.json")))
    failures, compared = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for problem in problems:
            name = os.path.basename(problem)
            s_out, d_out = os.path.join(tmp, "s-" + name), os.path.join(tmp, "d-" + name)
            s_code, d_code = synth(static, problem, s_out), synth(dynamic, problem, d_out)
            if s_code != d_code:
                failures.append("%s: exit %d (static) against %d (dynamic)" % (name, s_code, d_code))
                continue
            if os.path.exists(s_out) != os.path.exists(d_out):
                failures.append("%s: only one binary wrote a certificate" % name)
                continue
            if not os.path.exists(s_out):
                print("same     %s: exit %d, no certificate from either" % (name, s_code))
                continue
            with open(s_out) as f:
                s_text = f.read()
            with open(d_out) as f:
                d_text = f.read()
            s_doc, d_doc = json.loads(s_text), json.loads(d_text)
            for doc in (s_doc, d_doc):
                if "seconds" not in doc.get("solver", {}):
                    failures.append("%s: no solver.seconds (the comparison assumes it)" % name)
                doc.get("solver", {}).pop("seconds", None)
            diff = differences(s_doc, d_doc)
            if diff:
                failures.append("%s: %d fields differ, first: %s" % (name, len(diff), "; ".join(diff[:3])))
                continue
            if SECONDS.sub(r"\1 0", s_text) != SECONDS.sub(r"\1 0", d_text):
                failures.append("%s: equal values but different bytes" % name)
                continue
            compared += 1
            print("same     %s: exit %d, certificate identical but solver.seconds" % (name, s_code))
    for f in failures:
        print("FAIL " + f)
    print("%d passed, %d failed" % (compared, len(failures)))
    return 1 if failures or compared == 0 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
