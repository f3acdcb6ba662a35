#!/usr/bin/env bash
# One task of a Slurm job array of a helisynth sweep: task I of N runs shard I/N into
# OUTDIR/shard-I.jsonl (resuming it when the task is requeued).
#
#   sbatch --array=0-$((N-1)) scripts/sweep.sbatch OUTDIR PROBLEM SWEEP-ARGS...
#
# HELISYNTH (environment) is the binary, default `helisynth` on PATH; scripts/sweep-slurm.sh
# sets it and submits the array and the merge. Each task runs -j SLURM_CPUS_PER_TASK (default 1)
# worker processes.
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
task=$SLURM_ARRAY_TASK_ID
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX - SLURM_ARRAY_TASK_MIN + 1))}
exec "${HELISYNTH:-helisynth}" sweep "$problem" --shard "$task/$count" -j "${SLURM_CPUS_PER_TASK:-1}" \
  --resume -o "$outdir/shard-$task.jsonl" "$@"
