#!/usr/bin/python3
"""A replay's verdict does not depend on which variant of libm the processor gets.

    /usr/bin/python3 tests/portable_arithmetic.py HELISYNTH

glibc chooses an FMA or a plain variant of sin, cos and pow when it is loaded; GLIBC_TUNABLES=
glibc.cpu.hwcaps=-AVX2,-FMA makes a machine with FMA take the plain one, as a processor without
FMA would. First this test shows, through ctypes, that the two variants really give different
results here (else it has nothing to show and is skipped, exit 77, as on a processor without
FMA). Then, with the portable arithmetic (src/loop/portable_math.hpp):
  - `simulate --csv` of the paper's scenario and of the near-hover problem: the same bytes;
  - a certificate synthesised under one variant is VALID under the other, both ways;
  - a campaign's records are the same bytes, and `verify --campaign` accepts it under the other;
and the certificates and campaigns written before integration.arithmetic existed
(tests/data/legacy/, made by helisynth c3363a6 on a processor with FMA) are replayed in libm's
arithmetic: VALID under the default variant, with the verifier saying so; and one of them,
default.cert.json, REJECTED under the plain variant: the dependence on the processor that the
portable arithmetic removes, reproduced.
"""
import ctypes
import hashlib
import json
import os
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PLAIN = dict(os.environ, GLIBC_TUNABLES="glibc.cpu.hwcaps=-AVX2,-FMA")
DEFAULT = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
LEGACY = os.path.join(ROOT, "tests", "data", "legacy")

LIBM_PROBE = r"""
import ctypes, hashlib, struct
m = ctypes.CDLL("libm.so.6")
for f in ("sin", "cos", "pow"):
    getattr(m, f).restype = ctypes.c_double
m.sin.argtypes = m.cos.argtypes = [ctypes.c_double]
m.pow.argtypes = [ctypes.c_double, ctypes.c_double]
h = hashlib.sha256()
for i in range(1, 200001):
    x = i * 1e-4 + 0.1234567
    h.update(struct.pack("<3d", m.sin(x), m.cos(x), m.pow(x * 1e-3, -0.2)))
print(h.hexdigest())
"""

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


def run(args, env, **kw):
    return subprocess.run(args, env=env, capture_output=True, text=True, **kw)


def libm_digest(env):
    return run([sys.executable, "-c", LIBM_PROBE], env).stdout.strip()


def main():
    helisynth = os.path.abspath(sys.argv[1])
    flags = open("/proc/cpuinfo").read()
    if " fma" not in flags or " avx2" not in flags:
        print("skipped: this processor has no FMA/AVX2, so glibc has only the plain variant here")
        return 77
    if libm_digest(DEFAULT) == libm_digest(PLAIN):
        print("skipped: GLIBC_TUNABLES does not change libm's results here (nothing to show)")
        return 77
    check(True, "libm's sin, cos and pow differ between the default and the plain variant on this machine")
    with tempfile.TemporaryDirectory() as tmp:
        paper = json.load(open(os.path.join(ROOT, "problems", "paper-gains-replay.json")))
        paper["scenario"]["step"] = 0.001
        paper_file = os.path.join(tmp, "paper-1ms.json")
        json.dump(paper, open(paper_file, "w"))
        for name, problem in (("paper 1 ms", paper_file), ("near-hover", os.path.join(ROOT, "problems", "near-hover.json"))):
            texts = []
            for tag, env in (("default", DEFAULT), ("plain", PLAIN)):
                csv = os.path.join(tmp, "%s-%s.csv" % (name.replace(" ", "_"), tag))
                args = [helisynth, "simulate", problem, "--csv", csv]
                if name == "near-hover":
                    cert = os.path.join(tmp, "nh-for-csv.cert.json")
                    if not os.path.exists(cert):
                        run([helisynth, "synth", problem, "-o", cert], DEFAULT, check=True)
                    args += ["--cert", cert]
                r = run(args, env)
                check(r.returncode == 0, "simulate %s (%s variant) exits 0, got %d" % (name, tag, r.returncode))
                texts.append(open(csv, "rb").read() if os.path.exists(csv) else b"")
            check(texts[0] == texts[1] and len(texts[0]) > 1000,
                  "simulate --csv of %s: the same bytes under both variants" % name)

        for problem in ("near-hover", "default", "certified"):
            path = os.path.join(ROOT, "problems", problem + ".json")
            for made, checked in (("default", "plain"), ("plain", "default")):
                cert = os.path.join(tmp, "%s-%s.cert.json" % (problem, made))
                run([helisynth, "synth", path, "-o", cert], DEFAULT if made == "default" else PLAIN, check=True)
                arithmetic = json.load(open(cert))["replay"]["integration"].get("arithmetic")
                r = run([helisynth, "verify", cert], DEFAULT if checked == "default" else PLAIN)
                check(r.returncode == 0 and arithmetic == "portable",
                      "%s synthesised under the %s variant (arithmetic %s) is VALID under the %s one (exit %d)%s"
                      % (problem, made, arithmetic, checked, r.returncode,
                         "" if r.returncode == 0 else ": " + r.stdout[-400:]))

        cert = os.path.join(tmp, "near-hover-default.cert.json")
        outs = []
        for tag, env in (("default", DEFAULT), ("plain", PLAIN)):
            out = os.path.join(tmp, "campaign-%s.jsonl" % tag)
            r = run([helisynth, "clear", cert, "--uncertain", "scenario.plant.mass=*0.9:1.1",
                     "--uncertain", "scenario.initial_state=*0.9:1.1", "--samples", "120", "--seed", "3",
                     "-j", "2", "-o", out], env)
            check(r.returncode in (0, 1), "clear under the %s variant ran (exit %d)" % (tag, r.returncode))
            outs.append(open(out, "rb").read() if os.path.exists(out) else b"")
        check(outs[0] == outs[1] and outs[0].count(b"\n") == 121,
              "a campaign of 120 samples: the same records, byte for byte, under both variants")
        r = run([helisynth, "verify", cert, "--campaign", os.path.join(tmp, "campaign-default.jsonl")], PLAIN)
        check(r.returncode == 0, "verify --campaign under the plain variant accepts the default variant's campaign")

    # Written by helisynth c3363a6 (libm arithmetic, default variant on a processor with FMA).
    cert = os.path.join(LEGACY, "near-hover.cert.json")
    legacy = json.load(open(cert))
    check("arithmetic" not in legacy["replay"]["integration"], "the legacy certificate records no arithmetic")
    r = run([helisynth, "verify", cert], DEFAULT)
    check(r.returncode == 0 and "replayed with the C library's sin, cos and pow" in r.stdout,
          "the legacy certificate is VALID, replayed in libm's arithmetic and saying so (exit %d)" % r.returncode)
    r = run([helisynth, "verify", cert, "--campaign", os.path.join(LEGACY, "near-hover.campaign.jsonl")], DEFAULT)
    check(r.returncode == 0, "the legacy campaign (header without integration.arithmetic) verifies (exit %d)%s"
          % (r.returncode, "" if r.returncode == 0 else ": " + r.stdout[-400:]))
    # What the portable arithmetic fixes, shown on a legacy certificate of problems/default.json:
    # VALID under the variant it was made with, REJECTED under the other (dopri5's largest error
    # estimate moves by 4e-6 relative, beyond the verifier's 1e-9).
    cert = os.path.join(LEGACY, "default.cert.json")
    r = run([helisynth, "verify", cert], DEFAULT)
    check(r.returncode == 0, "the legacy default.cert.json is VALID under the variant it was made with (exit %d)" % r.returncode)
    r = run([helisynth, "verify", cert], PLAIN)
    check(r.returncode == 1 and "max_error_estimate" in r.stdout,
          "and REJECTED under the plain variant, on max_error_estimate (exit %d): the dependence on the processor "
          "that the portable arithmetic removes" % r.returncode)
    print("%d check(s) failed" % len(failures) if failures else "all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
