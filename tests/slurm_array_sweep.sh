#!/usr/bin/env bash
# ctest (label "slurm"): a real Slurm job-array sweep against the single-process sweep.
# Starts a throwaway one-node cluster (scripts/slurm-local.sh), submits a 4-task array and its
# merge through scripts/sweep-slurm.sh --wait, checks that the merged file equals
# `helisynth sweep` record by record (all but the timings), and stops the cluster on every exit
# path. A cluster that does not come up is a failure, not a skip.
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
echo "slurm_array_sweep: PASS in $(($(date +%s) - start)) s"
