#!/usr/bin/env bash
# ctest (label "slurm"): the Slurm scripts' argument and process hygiene, through the scripts
# as a user calls them, without a running cluster (tests/slurm_array_sweep.sh has the real
# cluster). Every injection attempt carries a command that would create a marker file; the
# marker must never appear.
#
#   bash tests/slurm_scripts.sh BUILD/helisynth
#
# - sweep-slurm.sh with no binary, or HELISYNTH not a binary: exit 2 and one line that names
#   what was looked for and how to fix it;
# - N read as decimal (08 -> 8 tasks, 010 -> 10: the --array range and the merge job's N that a
#   stand-in sbatch receives); N that is not 1..10000 in digits refused (exit 2) before any
#   submission;
# - an OUTDIR with a backslash refused before any submission; an OUTDIR with `%` and shell
#   metacharacters reaches sbatch unchanged as an argument, and in --output with `%` doubled;
# - slurm-local.sh: HELISYNTH_SLURM_TIMEOUT and the port variables digits only (an expression
#   with a command substitution is refused and not run), DIR characters checked;
# - `stop DIR` signals nothing and removes nothing when DIR has no marker of `start` (a harmless
#   `sleep` named by DIR's *.pid files survives), nor when a marker names a process that is not
#   the recorded daemon;
# - a `start` that fails (slurmd missing, or the node never idle) stops the munged and slurmctld
#   it started and removes the folder it created. Needs root, munged and slurmctld (as the
#   cluster test).
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 HELISYNTH" >&2; exit 2; }
bin=$(readlink -f "$1")
src=$(cd "$(dirname "$0")/.." && pwd)
t0=$(date +%s.%N)
fail() { echo "slurm_scripts: FAIL: $*" >&2; exit 1; }
lap() { echo "slurm_scripts: $1 ok at $(printf '%.1f' "$(echo "$(date +%s.%N) - $t0" | bc)") s"; }

work=$(mktemp -d /tmp/helisynth-slurm-scripts.XXXXXX)
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  # A stand-in slurmd that a failed check left behind (its command line names $work).
  for p in $(pgrep -f -- "$work/slurmd-" || true); do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
tag=PWNED-${work##*.}  # marker file name, unique to this run
cd "$work"
no_marker() {  # the marker may not exist where an injected command would run: in the cwd of
  # the scripts ($work, or a folder in it) or of their jobs, /tmp, ~
  local hits
  hits=$(find "$work" -name "$tag*" | head -n 3; compgen -G "/tmp/$tag*" || true; compgen -G "$HOME/$tag*" || true)
  [ -z "$hits" ] || fail "$1: an injected command ran (found $hits)"
}
# A payload that runs a command in any shell that parses it (sh, bash; $(), ``, ;, eval).
payload="x'\"\$(touch $tag-1)\`touch $tag-2\`;touch $tag-3;\$((a[\$(touch $tag-4)]))"

# run RC NAME CMD...: runs CMD, its stdout and stderr in $work/out and $work/err, expects RC.
run() {
  local want=$1 name=$2 rc=0
  shift 2
  "$@" >"$work/out" 2>"$work/err" || rc=$?
  [ "$rc" -eq "$want" ] || { cat "$work/err" >&2; fail "$name: exit $rc, expected $want"; }
  no_marker "$name"
}
one_line() {  # NAME WORD...: stderr is one line holding every WORD
  local name=$1 w
  shift
  [ "$(wc -l <"$work/err")" -eq 1 ] || { cat "$work/err" >&2; fail "$name: not a one-line error"; }
  for w in "$@"; do
    grep -qF -- "$w" "$work/err" || { cat "$work/err" >&2; fail "$name: the error does not name '$w'"; }
  done
}

# ---- sweep-slurm.sh without a binary: a copy of the scripts where no build/ is next to them.
mkdir -p "$work/copy/scripts" "$work/emptybin"
cp "$src/scripts/sweep-slurm.sh" "$src/scripts/sweep.sbatch" "$src/scripts/slurm-merge.sh" "$work/copy/scripts/"
problem=$src/problems/aerospace2023.json
run 2 "no binary" env -u HELISYNTH PATH="$work/emptybin:/usr/bin:/bin" \
  bash "$work/copy/scripts/sweep-slurm.sh" 2 "$problem" "$work/o1" --vary lmi.M1=0.05,0.2
one_line "no binary" "no helisynth binary" HELISYNTH "$work/copy/build/helisynth" PATH "cmake --build"
[ ! -e "$work/o1" ] || fail "no binary: OUTDIR was created"
run 2 "HELISYNTH not a binary" env HELISYNTH="$work/missing/helisynth" \
  bash "$work/copy/scripts/sweep-slurm.sh" 2 "$problem" "$work/o1" --vary lmi.M1=0.05,0.2
one_line "HELISYNTH not a binary" "HELISYNTH=$work/missing/helisynth" "not an executable file"

lap "no binary"

# ---- a stand-in sbatch that records each call's arguments (NUL-separated) and prints a job id.
fake=$work/fakebin
mkdir -p "$fake"
cat >"$fake/sbatch" <<'EOF'
#!/usr/bin/env bash
n=$(ls "$FAKE_LOG" | wc -l)
printf '%s\0' "$@" >"$FAKE_LOG/call-$n"
echo "$((4242 + n))"
EOF
chmod +x "$fake/sbatch"
export FAKE_LOG=$work/calls
submit() {  # RC NAME N OUTDIR: sweep-slurm.sh through the stand-in sbatch
  rm -rf "$FAKE_LOG"
  mkdir -p "$FAKE_LOG"
  run "$1" "$2" env HELISYNTH="$bin" PATH="$fake:$PATH" \
    bash "$src/scripts/sweep-slurm.sh" "$3" "$problem" "$4" --vary lmi.M1=0.05,0.2
}
calls() { ls "$FAKE_LOG" | wc -l; }
arg_of() {  # CALL PREFIX: the argument of call CALL that starts with PREFIX
  local -a a
  mapfile -d '' a <"$FAKE_LOG/call-$1"
  local x
  for x in "${a[@]}"; do case "$x" in "$2"*) printf '%s' "${x#"$2"}"; return 0 ;; esac; done
  return 1
}
last_args() {  # CALL K: the last K arguments of call CALL, one per line
  local -a a
  mapfile -d '' a <"$FAKE_LOG/call-$1"
  printf '%s\n' "${a[@]: -$2}"
}

for spec in 08:8 010:10 0010000:10000; do
  n=${spec%%:*} want=${spec#*:}
  submit 0 "N=$n" "$n" "$work/o-$n"
  [ "$(calls)" -eq 2 ] || fail "N=$n: $(calls) sbatch calls, expected 2"
  [ "$(arg_of 0 --array=)" = "0-$((want - 1))" ] ||
    fail "N=$n: --array=$(arg_of 0 --array=), expected 0-$((want - 1))"
  [ "$(last_args 1 3)" = "$src/scripts/slurm-merge.sh
$work/o-$n
$want" ] || fail "N=$n: the merge job's arguments are $(last_args 1 3 | tr '\n' ' ')"
done
for n in 000 10001 99999999999999999999 -1 1e3 0x10 " 8" "" "a[\$(touch $tag-5)]" "$payload"; do
  submit 2 "N='$n'" "$n" "$work/o-bad"
  one_line "N='$n'" "N must be a whole number"
  [ "$(calls)" -eq 0 ] || fail "N='$n': sbatch was called"
done

lap "N"

# OUTDIR: a backslash is refused (Slurm drops it from --output paths), before any submission.
submit 2 "OUTDIR with a backslash" 2 "$work/back\\slash"
one_line "OUTDIR with a backslash" backslash
[ "$(calls)" -eq 0 ] || fail "OUTDIR with a backslash: sbatch was called"
[ ! -e "$work/back\\slash" ] || fail "OUTDIR with a backslash: it was created"
# `%` is doubled in --output and nowhere else; the rest of OUTDIR arrives byte for byte.
hostile="$work/p %j %% %A	$payload"
submit 0 "OUTDIR with % and shell syntax" 2 "$hostile"
[ "$(arg_of 0 --output=)" = "${hostile//%/%%}/slurm-%A_%a.out" ] || fail "array --output=$(arg_of 0 --output=)"
[ "$(arg_of 1 --output=)" = "${hostile//%/%%}/merge-%j.out" ] || fail "merge --output=$(arg_of 1 --output=)"
[ "$(last_args 0 4 | head -n 1)" = "$hostile" ] || fail "the array job's OUTDIR argument changed"
[ "$(last_args 1 2 | head -n 1)" = "$hostile" ] || fail "the merge job's OUTDIR argument changed"
[ -d "$hostile" ] || fail "OUTDIR with % and shell syntax: not created under its own name"
! grep -qa -e --wrap "$FAKE_LOG"/call-* || fail "a job is submitted with --wrap (a shell command line)"

lap "OUTDIR"

# ---- slurm-local.sh: environment numbers are digits only; DIR characters are checked.
local_sh=$src/scripts/slurm-local.sh
for v in "a[\$(touch $tag-6)]" "\$(touch $tag-7)" 1e3 -5 " 60" 0x10 99999999999 0 3601; do
  run 2 "HELISYNTH_SLURM_TIMEOUT='$v'" env HELISYNTH_SLURM_TIMEOUT="$v" bash "$local_sh" start "$work/c1"
  one_line "HELISYNTH_SLURM_TIMEOUT='$v'" HELISYNTH_SLURM_TIMEOUT
  [ ! -e "$work/c1" ] || fail "HELISYNTH_SLURM_TIMEOUT='$v': DIR was created"
done
for var in HELISYNTH_SLURMD_PORT HELISYNTH_SLURMCTLD_PORT; do
  run 2 "$var with a newline" env "$var=6818
Prolog=$work/$tag-8" bash "$local_sh" start "$work/c1"
  one_line "$var with a newline" "$var"
  [ ! -e "$work/c1" ] || fail "$var with a newline: DIR was created"
done
for d in "$work/a b" "$work/\$(touch $tag-9)" "$work/x
Prolog=$work/$tag-10" "$work/p%n"; do
  run 2 "DIR '$d'" bash "$local_sh" start "$d"
  [ ! -e "$d" ] || fail "DIR '$d' was created"
  run 2 "stop DIR '$d'" bash "$local_sh" stop "$d"
done

lap "environment and DIR"

# ---- stop: a foreign or stale pid file is never signalled, a folder it did not make is kept.
sleep 300 &
victim=$!
pids+=("$victim")
foreign=$work/foreign
mkdir "$foreign"
for f in slurmd slurmctld munged other; do echo "$victim" >"$foreign/$f.pid"; done
echo 999999999 >"$foreign/stale.pid"
run 1 "stop DIR without a marker" bash "$local_sh" stop "$foreign"
one_line "stop DIR without a marker" "$foreign" "nothing stopped"
kill -0 "$victim" 2>/dev/null || fail "stop DIR without a marker killed the process of a foreign pid file"
[ "$(ls "$foreign" | wc -l)" -eq 5 ] || fail "stop DIR without a marker removed files"
# A marker naming the sleep as slurmd (right start time, wrong name) or with a wrong start time.
start_of() { local s; s=$(cat "/proc/$1/stat"); s=${s##*) }; read -r -a f <<<"$s"; echo "${f[19]}"; }
vstart=$(start_of "$victim")
forged=$work/forged
mkdir "$forged"
printf 'helisynth-slurm-local 1\ncreated_dir 1\ndaemon slurmd %s %s\ndaemon munged %s %s\n' \
  "$victim" "$vstart" "$victim" "$((vstart + 1))" >"$forged/slurm-local.marker"
echo keep >"$forged/notes.txt"
run 0 "stop DIR with a forged marker" bash "$local_sh" stop "$forged"
kill -0 "$victim" 2>/dev/null || fail "stop DIR with a forged marker killed a process that is not the daemon"
[ "$(ls -A "$forged")" = notes.txt ] || fail "stop DIR with a forged marker: left $(ls -A "$forged" | tr '\n' ' ')"
# A marker this script did not write (an unknown line) is not trusted at all.
printf 'helisynth-slurm-local 1\ndaemon slurmd %s %s\nrm -rf /\n' "$victim" "$vstart" >"$forged/slurm-local.marker"
run 1 "stop DIR with a foreign marker" bash "$local_sh" stop "$forged"
[ -f "$forged/slurm-local.marker" ] && [ -f "$forged/notes.txt" ] || fail "a foreign marker's folder was changed"

lap "stop"

# ---- a failed start stops what it started. A stand-in slurmd (first on PATH) records the
# live processes of this cluster (munged, slurmctld: their command lines name DIR), then either
# fails or exits 0 without starting (the node never comes up: HELISYNTH_SLURM_TIMEOUT=1).
if [ "$(id -u)" -ne 0 ]; then fail "the failed-start checks need root (as the cluster test)"; fi
alive_of() {  # DIR: the running (not zombie) processes whose command line names DIR
  local p st
  for p in $(pgrep -f -- "$1" || true); do
    [ "$p" = "$$" ] && continue
    st=$(cat "/proc/$p/stat" 2>/dev/null) || continue
    st=${st##*) }
    case "$st" in Z*|X*) continue ;; esac
    echo "$p $(cat "/proc/$p/comm" 2>/dev/null)"
  done
}
for mode in fails never-idle; do
  sd=$work/slurmd-$mode
  mkdir -p "$sd"
  # "never-idle" daemonises a process named slurmd that writes slurmd.pid and never registers.
  cat >"$sd/slurmd" <<EOF
#!/bin/bash
if [ "\$1" = child ]; then while :; do sleep 0.2; done; fi
pgrep -a -f -- "$work/c-$mode/" | grep -E 'munged|slurmctld' >"$work/seen-$mode" || true
[ "$mode" = fails ] && exit 1
conf=\$2  # slurm-local.sh runs: slurmd -f CONF -N HOST
"\$0" child "\$conf" </dev/null >/dev/null 2>&1 &
echo \$! >"\${conf%/slurm.conf}/slurmd.pid"
EOF
  chmod +x "$sd/slurmd"
  run 1 "failed start ($mode)" env PATH="$sd:$PATH:/usr/sbin:/sbin" HELISYNTH_SLURM_TIMEOUT=1 \
    bash "$local_sh" start "$work/c-$mode"
  grep -q "start failed: stopping what it started" "$work/err" || { cat "$work/err" >&2; fail "failed start ($mode): no cleanup message"; }
  if [ "$mode" = fails ]; then want="slurmd did not start"; else want="the node did not become idle in 1 s"; fi
  grep -qF "$want" "$work/err" || { cat "$work/err" >&2; fail "failed start ($mode): not '$want'"; }
  grep -q munged "$work/seen-$mode" && grep -q slurmctld "$work/seen-$mode" ||
    fail "failed start ($mode): munged and slurmctld were not running when slurmd started"
  left=$(alive_of "$work/c-$mode/")
  [ -z "$left" ] || fail "failed start ($mode) left daemons running: $left"
  [ ! -e "$work/c-$mode" ] || fail "failed start ($mode) left its folder: $(ls -A "$work/c-$mode" | tr '\n' ' ')"
done
kill -0 "$victim" 2>/dev/null || fail "the harmless sleep died"
no_marker "the end"
echo "slurm_scripts: PASS in $(printf '%.1f' "$(echo "$(date +%s.%N) - $t0" | bc)") s"
