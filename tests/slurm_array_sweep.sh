#!/usr/bin/env bash
# ctest (label "slurm"): a real Slurm job-array sweep against the single-process sweep.
# Starts a throwaway one-node cluster (scripts/slurm-local.sh), submits a 4-task array and its
# merge through scripts/sweep-slurm.sh --wait, checks that the merged file equals
# `helisynth sweep` record by record (all but the timings), and stops the cluster on every exit
# path. A cluster that does not come up is a failure, not a skip.
# On the same cluster (issue 19 item 6):
# - a sweep whose OUTDIR, PROBLEM and binary (HELISYNTH) lie in a folder named with a space, a
#   tab, both quotes, `;` and `#` (with which the old `printf %q` command line ran a command in
#   the merge job's /bin/sh), `$(...)`, backquotes, `$((a[$(...)]))`, Slurm's `%j %% %A %a` and
#   a newline, with N=010: ten tasks, the merge equal to the single-process sweep, every log
#   under its literal name in OUTDIR, nothing created elsewhere, and no marker file of the
#   injected commands;
# - `slurm-local.sh stop` with a stale and a foreign pid file in DIR (a harmless `sleep`'s pid,
#   also written over slurmctld.pid) and a forged marker in another folder naming the running
#   slurmd with a wrong start time: the sleep and the cluster survive what is not theirs; the
#   real stop ends exactly the three recorded daemons and leaves the files it did not create.
#
#   bash tests/slurm_array_sweep.sh BUILD/helisynth
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 HELISYNTH" >&2; exit 2; }
bin=$(readlink -f "$1")
src=$(cd "$(dirname "$0")/.." && pwd)
fail() { echo "slurm_array_sweep: FAIL: $*" >&2; exit 1; }

# One test cluster at a time on this machine (other worktrees, repeated runs); the lock also
# lets this run stop a cluster that a killed earlier run left behind.
lock=/tmp/helisynth-slurm-test.lock
last=/tmp/helisynth-slurm-test.last
exec 9>"$lock"
flock -w 120 9 || fail "another Slurm test held $lock for 2 minutes"
if [ -s "$last" ]; then
  stale=$(cat "$last")
  [ -d "$stale" ] && bash "$src/scripts/slurm-local.sh" stop "$stale" >/dev/null 2>&1 || true
fi

work=$(mktemp -d /tmp/helisynth-slurm-test.XXXXXX)
cluster=$work/cluster
echo "$cluster" >"$last"
cleanup() {
  bash "$src/scripts/slurm-local.sh" stop "$cluster" >/dev/null 2>&1 || true
  rm -rf "$work"
  rm -f "$last"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

start=$(date +%s)
timeout 120 bash "$src/scripts/slurm-local.sh" start "$cluster" >/dev/null ||
  fail "the local Slurm cluster did not start (scripts/slurm-local.sh; needs root and slurm-wlm, munge)"
echo "slurm_array_sweep: cluster up in $(($(date +%s) - start)) s"
export SLURM_CONF=$cluster/slurm.conf

problem=$src/problems/aerospace2023.json
grid=(--vary lmi.M1=0.05,0.2 --vary lmi.M2=0.1:0.4:5 --vary lmi.epsilon.4=0.5,1)
"$bin" sweep "$problem" "${grid[@]}" -j 1 -o "$work/single.jsonl" || fail "the single-process sweep failed"

status=0
HELISYNTH=$bin timeout 300 bash "$src/scripts/sweep-slurm.sh" 4 "$problem" "$work/slurm" --wait "${grid[@]}" ||
  status=$?
if [ "$status" -ne 0 ]; then
  for f in "$work"/slurm/*.out; do [ -f "$f" ] && { echo "--- $f" >&2; cat "$f" >&2; }; done
  [ "$status" -eq 124 ] && fail "sweep-slurm.sh --wait did not return in 300 s"
  fail "sweep-slurm.sh exited with $status"
fi
for i in 0 1 2 3; do
  [ -s "$work/slurm/shard-$i.jsonl" ] || fail "no output of array task $i"
done

python3 "$src/tests/same_sweep.py" 20 "$work/single.jsonl" "$work/slurm/sweep.jsonl" ||
  fail "the merged Slurm sweep differs from the single-process sweep"
echo "slurm_array_sweep: array sweep equal to the single-process sweep at $(($(date +%s) - start)) s"

# ---- a clearance campaign as a 3-task array (HELISYNTH_SUBCOMMAND=clear, issue 16): the merged
# file is the single-process campaign's, byte for byte (a campaign record has no timing field).
gains=$src/problems/paper-gains-replay.json
campaign=(--uncertain scenario.initial_state.1=0.25:0.35 --uncertain scenario.initial_state.5=*0.9:1.1 --samples 8 --seed 5 -q)
status=0
"$bin" clear "$gains" "${campaign[@]}" -j 1 -o "$work/single-campaign.jsonl" || status=$?
[ "$status" -le 1 ] || fail "the single-process campaign failed (exit $status)"
status=0
HELISYNTH=$bin HELISYNTH_SUBCOMMAND=clear timeout 300 bash "$src/scripts/sweep-slurm.sh" 3 "$gains" "$work/campaign" \
  --wait "${campaign[@]}" || status=$?
if [ "$status" -ne 0 ]; then
  for f in "$work"/campaign/*.out; do [ -f "$f" ] && { echo "--- $f" >&2; cat "$f" >&2; }; done
  fail "sweep-slurm.sh of a campaign exited with $status"
fi
cmp "$work/single-campaign.jsonl" "$work/campaign/sweep.jsonl" ||
  fail "the merged Slurm campaign differs from the single-process campaign"
echo "slurm_array_sweep: array campaign equal to the single-process campaign at $(($(date +%s) - start)) s"

# ---- a hostile folder name: nothing in it may run, N=010 is ten tasks.
tag=PWNED-${work##*.}
hostile="$work/h a b	c';touch $tag-0 #d\"e\$(touch $tag-1)\`touch $tag-2\`;touch $tag-3;\$((a[\$(touch $tag-4)]))%j%%%A%a
nl"
mkdir -p "$hostile/bin" "$work/cwd"
cp "$bin" "$hostile/bin/helisynth"
cp "$problem" "$hostile/problem.json"
grid10=(--vary lmi.M1=0.05:0.5:10)
"$bin" sweep "$problem" "${grid10[@]}" -j 1 -o "$work/single10.jsonl" || fail "the 10-point single-process sweep failed"
status=0
ids=$(cd "$work/cwd" && HELISYNTH="$hostile/bin/helisynth" timeout 300 bash "$src/scripts/sweep-slurm.sh" 010 \
  "$hostile/problem.json" "$hostile/out" --wait "${grid10[@]}") || status=$?
hits=$(find "$work" -name "$tag*"; compgen -G "/tmp/$tag*" || true; compgen -G "$HOME/$tag*" || true)
[ -z "$hits" ] || fail "an injected command ran: $hits"
if [ "$status" -ne 0 ]; then
  for f in "$hostile"/out/*.out; do [ -f "$f" ] && { echo "--- $f" >&2; cat "$f" >&2; }; done
  fail "sweep-slurm.sh with a hostile OUTDIR exited with $status"
fi
read -r array merge <<<"$ids"
want=("merge-$merge.out" sweep.jsonl)
for i in $(seq 0 9); do want+=("shard-$i.jsonl" "slurm-${array}_$i.out"); done
got=$(cd "$hostile/out" && ls -A | sort)
[ "$got" = "$(printf '%s\n' "${want[@]}" | sort)" ] ||
  fail "OUTDIR holds $(echo "$got" | tr '\n' ' ') (expected ten shards, ten task logs, the merge log and sweep.jsonl)"
[ "$(ls -A "$work/cwd")" = "" ] || fail "the jobs wrote into the submit folder: $(ls -A "$work/cwd")"
[ "$(ls -A "$hostile" | sort | tr '\n' ' ')" = "bin out problem.json " ] ||
  fail "files appeared beside OUTDIR: $(ls -A "$hostile" | tr '\n' ' ')"
python3 "$src/tests/same_sweep.py" 10 "$work/single10.jsonl" "$hostile/out/sweep.jsonl" ||
  fail "the hostile-OUTDIR Slurm sweep differs from the single-process sweep"
echo "slurm_array_sweep: hostile OUTDIR, N=010: ten tasks, no injection at $(($(date +%s) - start)) s"

# ---- stop kills only what start recorded, removes only what it created.
sleep 300 &
victim=$!
trap 'kill "$victim" 2>/dev/null || true; cleanup' EXIT
mapfile -t daemons < <(awk '$1 == "daemon" {print $2 " " $3}' "$cluster/slurm-local.marker")
[ "${#daemons[@]}" -eq 3 ] || fail "the marker records ${#daemons[@]} daemons, expected 3"
# A forged marker in another folder: the real slurmd's pid with a wrong start time.
forged=$work/forged
mkdir "$forged"
slurmd_pid=$(awk '$1 == "daemon" && $2 == "slurmd" {print $3}' "$cluster/slurm-local.marker")
printf 'helisynth-slurm-local 1\ncreated_dir 1\ndaemon slurmd %s 1\n' "$slurmd_pid" >"$forged/slurm-local.marker"
bash "$src/scripts/slurm-local.sh" stop "$forged" || fail "stop of a folder with a forged marker failed"
[ "$(cat "/proc/$slurmd_pid/comm" 2>/dev/null)" = slurmd ] || fail "a forged marker's stop killed the real slurmd"
[ "$(sinfo -h -N -o %T | head -n 1)" = idle ] || fail "the cluster is not idle after a forged marker's stop"
# Stale and foreign pid files in the cluster's folder.
echo "$victim" >"$cluster/foreign.pid"
echo "$victim" >"$cluster/slurmctld.pid"
echo 999999999 >"$cluster/stale.pid"
bash "$src/scripts/slurm-local.sh" stop "$cluster" || fail "slurm-local.sh stop failed"
kill -0 "$victim" 2>/dev/null || fail "slurm-local.sh stop killed the process of a foreign pid file"
for d in "${daemons[@]}"; do
  read -r name pid <<<"$d"
  st=$(cat "/proc/$pid/stat" 2>/dev/null || true)
  st=${st##*) }
  case "$st" in ''|Z*|X*) ;; *) fail "$name (pid $pid) still runs after stop" ;; esac
done
[ "$(ls -A "$cluster" | sort | tr '\n' ' ')" = "foreign.pid stale.pid " ] ||
  fail "stop left or removed the wrong files: $(ls -A "$cluster" | tr '\n' ' ')"
kill "$victim"
echo "slurm_array_sweep: PASS in $(($(date +%s) - start)) s"
