#!/usr/bin/env bash
# One task of a Slurm job array of a helisynth sweep: task I of N runs shard I/N into
# OUTDIR/shard-I.jsonl (resuming it when the task is requeued).
#
#   sbatch --array=0-$((N-1)) scripts/sweep.sbatch OUTDIR PROBLEM SWEEP-ARGS...
#
# HELISYNTH (environment) is the binary, default `helisynth` on PATH; scripts/sweep-slurm.sh
# sets it and submits the array and the merge. Each task runs -j SLURM_CPUS_PER_TASK (default 1)
# worker processes. OUTDIR, PROBLEM and SWEEP-ARGS arrive as this script's arguments (sbatch
# passes an argument vector): no shell ever reads them.
#SBATCH --job-name=helisynth-sweep
#SBATCH --cpus-per-task=1
set -euo pipefail

if [ $# -lt 2 ] || [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "sweep.sbatch: submit as an array: sbatch --array=0-\$((N-1)) sweep.sbatch OUTDIR PROBLEM SWEEP-ARGS..." >&2
  exit 2
fi
outdir=$1
problem=$2
shift 2
# Slurm's numbers, checked as digits before any arithmetic (bash arithmetic would evaluate a
# variable holding an expression, command substitutions included) and read as decimal.
number() {
  case "${!1:-}" in ''|*[!0-9]*|??????????*) echo "sweep.sbatch: $1='${!1:-}' is not a task number" >&2; exit 2 ;; esac
  echo $((10#${!1}))
}
task=$(number SLURM_ARRAY_TASK_ID)
if [ -n "${SLURM_ARRAY_TASK_COUNT:-}" ]; then
  count=$(number SLURM_ARRAY_TASK_COUNT)
else
  max=$(number SLURM_ARRAY_TASK_MAX)
  min=$(number SLURM_ARRAY_TASK_MIN)
  count=$((max - min + 1))
fi
# HELISYNTH_SUBCOMMAND=clear runs a clearance campaign's shard instead (PROBLEM is then its
# certificate): its exit 1 (a sample violated) and 3 (a sample without a verdict) are results
# with every record written, not a failed task.
case "${HELISYNTH_SUBCOMMAND:-sweep}" in
  sweep)
    exec "${HELISYNTH:-helisynth}" sweep "$problem" --shard "$task/$count" -j "${SLURM_CPUS_PER_TASK:-1}" \
      --resume -o "$outdir/shard-$task.jsonl" "$@" ;;
  clear)
    status=0
    "${HELISYNTH:-helisynth}" clear "$problem" --shard "$task/$count" -j "${SLURM_CPUS_PER_TASK:-1}" \
      --resume -o "$outdir/shard-$task.jsonl" "$@" || status=$?
    case "$status" in 0|1|3) exit 0 ;; *) exit "$status" ;; esac ;;
  *) echo "sweep.sbatch: HELISYNTH_SUBCOMMAND must be sweep or clear, got '${HELISYNTH_SUBCOMMAND}'" >&2; exit 2 ;;
esac
