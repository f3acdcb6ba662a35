#!/usr/bin/env bash
# The merge job of scripts/sweep-slurm.sh: joins OUTDIR/shard-0.jsonl ... shard-(N-1).jsonl
# into OUTDIR/sweep.jsonl with `helisynth merge` (which checks that they are one sweep's shards
# holding every point once).
#
#   sbatch --dependency=afterok:ARRAY scripts/slurm-merge.sh OUTDIR N
#
# HELISYNTH (environment) is the binary, default `helisynth` on PATH. OUTDIR and N arrive as
# this script's arguments (sbatch passes an argument vector): no shell ever reads them.
#SBATCH --job-name=helisynth-merge
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: sbatch slurm-merge.sh OUTDIR N" >&2; exit 2; }
outdir=$1 n=$2
case "$n" in ''|*[!0-9]*) echo "slurm-merge.sh: N must be a whole number, got '$n'" >&2; exit 2 ;; esac
n=${n#"${n%%[!0]*}"}
[ -n "$n" ] && [ ${#n} -le 5 ] || { echo "slurm-merge.sh: N must be from 1 to 10000, got '$2'" >&2; exit 2; }
shards=()
for ((i = 0; i < n; i++)); do shards+=("$outdir/shard-$i.jsonl"); done
exec "${HELISYNTH:-helisynth}" merge "${shards[@]}" -o "$outdir/sweep.jsonl"
