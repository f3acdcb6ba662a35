#!/usr/bin/env bash
# Submits a helisynth sweep to Slurm as an N-task job array (scripts/sweep.sbatch) and a merge
# job that runs when every task has succeeded (--dependency=afterok) and writes
# OUTDIR/sweep.jsonl; with --wait, returns when the merge is done, with its exit code.
#
#   scripts/sweep-slurm.sh N PROBLEM OUTDIR [--wait] SWEEP-ARGS...
#   scripts/sweep-slurm.sh 16 problems/aerospace2023.json out/study --wait \
#       --vary lmi.M1=0:0.3:31 --vary lmi.M2=0:0.3:31
#
# The binary is $HELISYNTH, else build/helisynth of this checkout, else `helisynth` on PATH.
# Extra sbatch options for both jobs (partition, account, time): $SWEEP_SBATCH_OPTS.
# Prints the two job ids. If a task fails, the merge is cancelled (--kill-on-invalid-dep), so
# --wait returns non-zero instead of waiting forever; rerunning the same command resumes.
set -euo pipefail

usage() { echo "usage: $0 N PROBLEM OUTDIR [--wait] SWEEP-ARGS..." >&2; exit 2; }
[ $# -ge 3 ] || usage
n=$1 problem=$2 outdir=$3
shift 3
case "$n" in ''|*[!0-9]*) usage ;; esac
[ "$n" -ge 1 ] || usage
wait_flag=()
if [ "${1:-}" = "--wait" ]; then wait_flag=(--wait); shift; fi

here=$(cd "$(dirname "$0")" && pwd)
if [ -z "${HELISYNTH:-}" ]; then
  if [ -x "$here/../build/helisynth" ]; then HELISYNTH="$here/../build/helisynth"; else HELISYNTH=$(command -v helisynth); fi
fi
HELISYNTH=$(readlink -f "$HELISYNTH")
export HELISYNTH
[ -f "$problem" ] || { echo "sweep-slurm.sh: no problem file $problem" >&2; exit 2; }
problem=$(readlink -f "$problem")
mkdir -p "$outdir"
outdir=$(readlink -f "$outdir")

# Check the sweep arguments here (a bad key is exit 2 before any solve) rather than in N tasks.
"$HELISYNTH" sweep "$problem" --check "$@" >&2
read -r -a extra <<<"${SWEEP_SBATCH_OPTS:-}"

rm -f "$outdir/sweep.jsonl"  # so that --wait can tell a merge that ran from one that was cancelled
array=$(sbatch --parsable "${extra[@]}" --array="0-$((n - 1))" --job-name=helisynth-sweep \
  --output="$outdir/slurm-%A_%a.out" "$here/sweep.sbatch" "$outdir" "$problem" "$@")
array=${array%%;*}
shards=()
for ((i = 0; i < n; i++)); do shards+=("$outdir/shard-$i.jsonl"); done
merge_cmd=$(printf '%q ' "$HELISYNTH" merge "${shards[@]}" -o "$outdir/sweep.jsonl")
echo "sweep-slurm.sh: array job $array ($n tasks)" >&2
set +e
merge=$(sbatch --parsable "${extra[@]}" "${wait_flag[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --job-name=helisynth-merge --output="$outdir/merge-%j.out" --wrap "$merge_cmd")
status=$?
set -e
merge=${merge%%;*}
echo "sweep-slurm.sh: merge job $merge -> $outdir/sweep.jsonl" >&2
echo "$array $merge"
# sbatch --wait returns 0 for a merge that Slurm cancelled because a task failed: the merged
# file is the proof that the merge ran.
if [ ${#wait_flag[@]} -gt 0 ] && [ "$status" -eq 0 ] && [ ! -f "$outdir/sweep.jsonl" ]; then
  echo "sweep-slurm.sh: the merge did not run (an array task failed; see $outdir/slurm-${array}_*.out)" >&2
  exit 1
fi
exit "$status"
