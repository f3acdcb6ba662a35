#!/usr/bin/env python3
"""The folder layout of src/ as docs/ARCHITECTURE.md draws it (issue 20 item 1).

1. Every file of src/ is named in the Folders section, under its own folder's entry.
2. Only src/solver/<engine>/ includes the engine's headers (Ipopt), only the named files
   include NLopt, OpenSSL and valijson.
3. CMake's engine choice: HELISYNTH_NEWTON_ENGINE=ipopt configures, a name without a folder in
   src/solver/ is refused with a message naming the option (configure only, in temporary folders).
"""
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def folders_section():
    text = open(os.path.join(ROOT, "docs", "ARCHITECTURE.md"), encoding="utf-8").read()
    start = text.index("## Folders")
    end = text.index("\n## ", start + 1)
    entries = {}
    for entry in re.split(r"\n(?=- )", text[start:end]):
        m = re.match(r"- `(src/[a-z_/]+/)`", entry)
        if m:
            entries[m.group(1)] = entry
    return entries


def check_files_named():
    entries = folders_section()
    src = os.path.join(ROOT, "src")
    for dirpath, _, files in os.walk(src):
        folder = os.path.relpath(dirpath, ROOT) + "/"
        code = [f for f in files if f.endswith((".cpp", ".hpp", ".h"))]
        if not code:
            continue
        if folder not in entries:
            fail(f"docs/ARCHITECTURE.md has no entry for {folder}")
            continue
        for f in sorted(code):
            stem, ext = os.path.splitext(f)
            # `name.cpp`, `name.hpp`, or `name.cpp`/`.hpp` for a pair
            named = f"`{f}`" in entries[folder] or (
                ext == ".hpp" and re.search(rf"`{re.escape(stem)}\.cpp`/`\.hpp`", entries[folder]))
            if not named:
                fail(f"{folder}{f} is not named in the ARCHITECTURE.md entry of {folder}")


def check_includes():
    rules = [  # (include pattern, folders or files allowed)
        (r"#include\s*<(Ip[A-Za-z]*\.hpp|IpoptConfig\.h|HSLLoader\.h)>", ("src/solver/ipopt/",)),
        (r"#include\s*<nlopt", ("src/studies/nlopt_tune.cpp",)),
        (r"#include\s*<openssl/", ("src/formats/sha256.cpp",)),
        (r"#include\s*<valijson/", ("src/formats/json_schema", "src/formats/schema_messages.cpp",
                                   "src/formats/problem.cpp")),
    ]
    for dirpath, _, files in os.walk(os.path.join(ROOT, "src")):
        for f in files:
            path = os.path.relpath(os.path.join(dirpath, f), ROOT)
            text = open(os.path.join(ROOT, path), encoding="utf-8").read()
            for pattern, allowed in rules:
                if re.search(pattern, text) and not any(path.startswith(a) for a in allowed):
                    fail(f"{path} includes {pattern} (allowed only in {', '.join(allowed)})")
    for f in os.listdir(os.path.join(ROOT, "include", "helisynth")):
        text = open(os.path.join(ROOT, "include", "helisynth", f), encoding="utf-8").read()
        if re.search(r"#include\s*<(Ip|nlopt|openssl|valijson)", text):
            fail(f"include/helisynth/{f} includes a third-party engine header")


def configure(engine):
    with tempfile.TemporaryDirectory() as build:
        return subprocess.run(
            ["cmake", "-S", ROOT, "-B", build, f"-DHELISYNTH_NEWTON_ENGINE={engine}",
             "-DBUILD_TESTING=OFF", "-DHELISYNTH_BUILD_BENCH=OFF"],
            capture_output=True, text=True, timeout=300)


def check_engine_option():
    ok = configure("ipopt")
    if ok.returncode != 0:
        fail("configure with HELISYNTH_NEWTON_ENGINE=ipopt failed:\n" + ok.stderr[-2000:])
    bad = configure("nosuch")
    if bad.returncode == 0:
        fail("configure with HELISYNTH_NEWTON_ENGINE=nosuch succeeded")
    elif "HELISYNTH_NEWTON_ENGINE=nosuch: no folder src/solver/nosuch" not in bad.stderr:
        fail("the refusal does not name the option and the folder:\n" + bad.stderr[-2000:])


failed_checks = 0
for check in (check_files_named, check_includes, check_engine_option):
    before = len(failures)
    check()
    failed_checks += len(failures) > before
print(f"{3 - failed_checks} passed, {failed_checks} failed")
sys.exit(1 if failures else 0)
