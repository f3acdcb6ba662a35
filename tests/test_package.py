#!/usr/bin/python3
"""The Debian package and the CI recipes that install it (issue 18 items 2 and 3).

    /usr/bin/python3 tests/test_package.py --cpack CPACK --build BUILD --binary BUILD/helisynth
                                            --version V --static ON|OFF --manpage ON|OFF

1. `cpack -G DEB` (the build's CPackConfig.cmake) writes helisynth_V_amd64.deb into a temporary
   folder (never the build tree).
2. Its control fields: Package, Version, Architecture, and Depends equal to the packages that own
   the shared libraries the binary really needs (`readelf -d` NEEDED, each soname resolved with
   `ldconfig -p` and its owner found with `dpkg -S`: a second way to the answer dpkg-shlibdeps
   gives CPack); with HELISYNTH_STATIC nothing beyond libc6 and libnlopt0.
3. Its files (`dpkg-deb -c`): usr/bin/helisynth, both schemas, every problems/*.json, and the man
   page when help2man was found (a real man page: `.TH HELISYNTH 1`, the subcommands).
4. Extracted with `dpkg-deb -x` into a temporary root (nothing is installed on this machine): the
   extracted binary gives the build tree's --version, writes the same certificate bytes as the
   build tree's binary for the installed problems/near-hover.json (apart from solver.seconds), and
   its `verify` proves both certificates (VALID, exit 0).
5. The CI recipes of docs/GUIDE.md (```yaml ci-recipe blocks, GitHub Actions and GitLab): their
   shell steps run, in order, against this package: HELISYNTH_DEB is a file:// URL of it (curl
   fetches it for real), and `apt-get` is a stand-in on PATH that checks that the packages a step
   asks for are installed here and unpacks the local .deb into a temporary root (after checking
   that its Depends are installed here) instead of installing it; `helisynth` then resolves into
   that root. The verify step must pass on a certificate of the job's problem.
Exit 77 (ctest: skipped) with a message when cpack, dpkg-deb, file or python3-yaml is missing.
"""
import argparse
import glob
import gzip
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SECONDS = re.compile(r'("seconds":\s*)[-+0-9.eE]+')
failures = []


def fail(what):
    print("FAIL " + what)
    failures.append(what)


def check(cond, what):
    if cond:
        print("ok   " + what)
    else:
        fail(what)
    return cond


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def skip(why):
    print("SKIP test_package: " + why)
    sys.exit(77)


def build_package(args, tmp):
    out = os.path.join(tmp, "pkg")
    p = run([args.cpack, "-G", "DEB", "-B", out, "--config", os.path.join(args.build, "CPackConfig.cmake")])
    deb = os.path.join(out, "helisynth_%s_amd64.deb" % args.version)
    if not check(p.returncode == 0 and os.path.exists(deb), "cpack -G DEB wrote helisynth_%s_amd64.deb" % args.version):
        print(p.stdout[-2000:], p.stderr[-2000:])
        sys.exit(1)
    return deb


def owner_packages(binary):
    """The Debian packages owning the shared libraries `binary` needs (NEEDED entries)."""
    needed = re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", run(["readelf", "-d", binary]).stdout)
    cache = run(["ldconfig", "-p"]).stdout
    owners = set()
    for soname in needed:
        m = re.search(r"^\s*%s \(libc6,x86-64\) => (\S+)$" % re.escape(soname), cache, re.M)
        if not m:
            fail("%s: NEEDED %s not in the loader cache" % (binary, soname))
            continue
        path = os.path.realpath(m.group(1))
        found = None
        for candidate in (m.group(1), path, path.replace("/usr/lib/", "/lib/"), path.replace("/lib/", "/usr/lib/", 1)):
            q = run(["dpkg", "-S", candidate])
            if q.returncode == 0:
                found = q.stdout.split(":")[0].strip()
                break
        if found is None:
            fail("%s: no package owns %s" % (binary, path))
        else:
            owners.add(found)
    return needed, owners


def check_control(args, deb):
    field = lambda f: run(["dpkg-deb", "-f", deb, f]).stdout.strip()
    check(field("Package") == "helisynth", "Package: helisynth")
    check(field("Version") == args.version, "Version: %s" % args.version)
    check(field("Architecture") == "amd64", "Architecture: amd64")
    depends = {d.strip().split()[0] for d in field("Depends").split(",") if d.strip()}
    needed, owners = owner_packages(args.binary)
    print("     NEEDED %s; Depends: %s" % (", ".join(needed), field("Depends")))
    check(depends == owners, "Depends names exactly the owners of the NEEDED libraries %s" % sorted(owners))
    if args.static == "ON":
        check(depends <= {"libc6", "libnlopt0"}, "static binary: Depends nothing beyond libc6 and libnlopt0")
    return depends


def check_files(args, deb):
    listing = run(["dpkg-deb", "-c", deb]).stdout
    files = {line.split()[-1].lstrip(".") for line in listing.splitlines() if line.strip()}
    want = ["/usr/bin/helisynth", "/usr/share/helisynth/schemas/problem.schema.json",
            "/usr/share/helisynth/schemas/certificate.schema.json"]
    want += ["/usr/share/helisynth/problems/" + os.path.basename(p) for p in glob.glob(os.path.join(ROOT, "problems", "*.json"))]
    missing = [w for w in want if w not in files]
    check(not missing, "the package holds the binary, both schemas and %d bundled problems%s"
          % (len(want) - 3, (" (missing: %s)" % missing) if missing else ""))
    man = "/usr/share/man/man1/helisynth.1.gz"
    if args.manpage == "ON":
        check(man in files, "the package holds the man page %s" % man)
    else:
        print("note help2man was not found at configure time: no man page expected")
        check(man not in files, "no man page without help2man")


def check_extracted(args, deb, tmp):
    root = os.path.join(tmp, "root")
    check(run(["dpkg-deb", "-x", deb, root]).returncode == 0, "dpkg-deb -x into a temporary root")
    exe = os.path.join(root, "usr", "bin", "helisynth")
    v_build, v_pkg = run([args.binary, "--version"]).stdout, run([exe, "--version"]).stdout
    check(v_pkg == v_build and v_pkg.strip(), "extracted --version %r equals the build tree's" % v_pkg.strip())
    if args.manpage == "ON":
        page = gzip.open(os.path.join(root, "usr/share/man/man1/helisynth.1.gz"), "rt").read()
        check(".TH HELISYNTH \"1\"" in page or ".TH HELISYNTH 1" in page, "the man page has .TH HELISYNTH 1")
        check(all(s in page for s in ("synth", "verify", "sweep")), "the man page lists the subcommands")
    problem = os.path.join(root, "usr/share/helisynth/problems/near-hover.json")
    a, b = os.path.join(tmp, "build.cert.json"), os.path.join(tmp, "package.cert.json")
    ra, rb = run([args.binary, "synth", problem, "-q", "-o", a]), run([exe, "synth", problem, "-q", "-o", b])
    check(ra.returncode == 0 and rb.returncode == 0, "both binaries synth the installed near-hover.json (exit 0)")
    if os.path.exists(a) and os.path.exists(b):
        ta, tb = open(a).read(), open(b).read()
        check(len(SECONDS.findall(ta)) == 1, "one solver.seconds in the certificate")
        check(SECONDS.sub(r"\1 0", ta) == SECONDS.sub(r"\1 0", tb),
              "the extracted binary writes the build tree's certificate bytes (but solver.seconds)")
        for cert in (b, a):
            v = run([exe, "verify", cert])
            check(v.returncode == 0 and "VALID" in v.stdout, "the extracted verify proves %s" % os.path.basename(cert))
    return root


APT_SHIM = r"""#!/bin/bash
# test_package.py's stand-in for apt-get: installs nothing on this machine.
set -u
[ "${1:-}" = update ] && exit 0
[ "${1:-}" = install ] || { echo "apt-get stand-in: only update and install" >&2; exit 100; }
shift
for a in "$@"; do
  case "$a" in
    -*) ;;
    ./*.deb|/*.deb)
      for dep in $(dpkg-deb -f "$a" Depends | tr ',' '\n' | awk '{print $1}'); do
        dpkg-query -W -f='${Status}' "$dep" 2>/dev/null | grep -q "install ok installed" \
          || { echo "apt-get stand-in: Depends $dep is not installed here" >&2; exit 100; }
      done
      dpkg-deb -x "$a" "$HELISYNTH_TEST_ROOT" || exit 100
      echo "apt-get stand-in: unpacked $a into the test root" ;;
    *)
      dpkg-query -W -f='${Status}' "$a" 2>/dev/null | grep -q "install ok installed" \
        || { echo "apt-get stand-in: $a is not installed here" >&2; exit 100; } ;;
  esac
done
"""


def recipe_steps(doc):
    """(environment, shell steps) of a GitHub Actions workflow or a GitLab CI file."""
    env, steps = {}, []
    if "jobs" in doc:
        for job in doc["jobs"].values():
            env.update(job.get("env", {}))
            steps += [s["run"] for s in job.get("steps", []) if "run" in s]
    else:
        for job in doc.values():
            if isinstance(job, dict) and "script" in job:
                env.update(job.get("variables", {}))
                steps += list(job.get("before_script", [])) + list(job["script"])
    return env, steps


def ci_recipes():
    sys.path.insert(0, os.path.join(ROOT, "tests"))
    import test_docs
    import yaml
    with open(os.path.join(ROOT, "docs", "GUIDE.md")) as f:
        blocks = test_docs.blocks_of("docs/GUIDE.md", f.read())
    return [(b.where(), yaml.safe_load("\n".join(b.lines))) for b in blocks
            if b.lang == "yaml" and "ci-recipe" in b.info.split()[1:]]


def check_recipes(args, deb, tmp):
    recipes = ci_recipes()
    check(len(recipes) == 2, "docs/GUIDE.md has two ci-recipe blocks (GitHub Actions, GitLab)")
    shim = os.path.join(tmp, "shim")
    os.makedirs(shim)
    with open(os.path.join(shim, "apt-get"), "w") as f:
        f.write(APT_SHIM)
    os.chmod(os.path.join(shim, "apt-get"), 0o755)
    for n, (where, doc) in enumerate(recipes):
        env_vars, steps = recipe_steps(doc)
        work, root = os.path.join(tmp, "job%d" % n), os.path.join(tmp, "job%d-root" % n)
        os.makedirs(os.path.join(work, "problems"))
        os.makedirs(os.path.join(work, "certs"))
        os.makedirs(root)
        shutil.copy(os.path.join(ROOT, "problems", "near-hover.json"), os.path.join(work, "problems", "my-heli.json"))
        r = run([args.binary, "synth", "problems/my-heli.json", "-q", "-o", "certs/my-heli.cert.json"], cwd=work)
        check(r.returncode == 0, "%s: the job's certificate synthesised by the build tree" % where)
        env = dict(os.environ)
        env.update({k: str(v) for k, v in env_vars.items()})
        check("HELISYNTH_DEB" in env_vars, "%s: the recipe names its package in HELISYNTH_DEB" % where)
        env["HELISYNTH_DEB"] = "file://" + deb
        env["HELISYNTH_TEST_ROOT"] = root
        env["PATH"] = os.pathsep.join([os.path.join(root, "usr", "bin"), shim, env["PATH"]])
        check(shutil.which("helisynth", path=os.pathsep.join([shim, os.environ["PATH"]])) is None,
              "%s: no helisynth on PATH before the recipe installs one" % where)
        ok = True
        for step in steps:
            p = run(["bash", "-e", "-c", step], cwd=work, env=env, timeout=300)
            if p.returncode != 0:
                fail("%s: step %r exited %d: %s" % (where, step, p.returncode, (p.stderr or p.stdout).strip()[-400:]))
                ok = False
                break
        check(ok and os.path.exists(os.path.join(root, "usr", "bin", "helisynth")),
              "%s: %d shell steps ran against the local package" % (where, len(steps)))
        report = os.path.join(work, "report.xml")
        if check(os.path.exists(report), "%s: the verify step wrote report.xml" % where):
            text = open(report).read()
            check("<testcase" in text and "<failure" not in text, "%s: report.xml has a passing testcase" % where)


def main(argv):
    ap = argparse.ArgumentParser()
    for a in ("--cpack", "--build", "--binary", "--version", "--static", "--manpage"):
        ap.add_argument(a, required=True)
    args = ap.parse_args(argv)
    args.binary, args.build = os.path.abspath(args.binary), os.path.abspath(args.build)
    # file: CPack runs it before dpkg-shlibdeps (absent from a minimal Debian root).
    for tool in (args.cpack, "dpkg-deb", "dpkg", "readelf", "curl", "file"):
        if not shutil.which(tool):
            skip("%s is not installed" % tool)
    try:
        import yaml  # noqa: F401
    except ImportError:
        skip("python3-yaml is not installed (the CI recipes are YAML)")
    with tempfile.TemporaryDirectory() as tmp:
        deb = build_package(args, tmp)
        check_control(args, deb)
        check_files(args, deb)
        check_extracted(args, deb, tmp)
        check_recipes(args, deb, tmp)
    print("%d failed" % len(failures) if failures else "all package checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
