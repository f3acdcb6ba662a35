#!/usr/bin/env bash
# Submits a helisynth sweep to Slurm as an N-task job array (scripts/sweep.sbatch) and a merge
# job (scripts/slurm-merge.sh) that runs when every task has succeeded (--dependency=afterok)
# and writes OUTDIR/sweep.jsonl; with --wait, returns when the merge is done, with its exit code.
#
#   scripts/sweep-slurm.sh N PROBLEM OUTDIR [--wait] SWEEP-ARGS...
#   scripts/sweep-slurm.sh 16 problems/aerospace2023.json out/study --wait \
#       --vary lmi.M1=0:0.3:31 --vary lmi.M2=0:0.3:31
#
# N is decimal (a leading zero is allowed: 010 is ten tasks), 1 to 10000.
# The binary is $HELISYNTH, else build/helisynth of this checkout, else `helisynth` on PATH.
# HELISYNTH_SUBCOMMAND=clear submits a clearance campaign instead (PROBLEM: its certificate,
# SWEEP-ARGS: clear's --uncertain, --samples, --seed ...).
# Extra sbatch options for both jobs (partition, account, time): $SWEEP_SBATCH_OPTS, split at
# blanks (no quoting, no expansion).
# Prints the two job ids. If a task fails, the merge is cancelled (--kill-on-invalid-dep), so
# --wait returns non-zero instead of waiting forever; rerunning the same command resumes.
#
# No path or argument is ever parsed by a shell: the paths and SWEEP-ARGS reach both jobs as
# the job scripts' own arguments (sbatch passes them as an argument vector) and the binary as
# the exported HELISYNTH. In the --output paths a `%` of OUTDIR is doubled (Slurm's escape);
# an OUTDIR with a backslash is refused, since Slurm drops every backslash of an --output
# path (and then expands no pattern: all tasks would write one log).
set -euo pipefail

# An error is one line: a newline of a value in it is shown as \n.
die() { local m="sweep-slurm.sh: $*"; printf '%s\n' "${m//$'\n'/\\n}" >&2; exit 2; }
usage() { echo "usage: $0 N PROBLEM OUTDIR [--wait] SWEEP-ARGS..." >&2; exit 2; }
[ $# -ge 3 ] || usage
n=$1 problem=$2 outdir=$3
shift 3
# N: digits only, read as decimal (bash arithmetic would read 010 as octal and fail on 08).
case "$n" in ''|*[!0-9]*) die "N must be a whole number of tasks (1 to 10000), got '$n'" ;; esac
digits=${n#"${n%%[!0]*}"}  # without its leading zeros
[ -n "$digits" ] && [ ${#digits} -le 5 ] && [ "$digits" -le 10000 ] ||
  die "N must be a whole number of tasks from 1 to 10000, got '$n'"
n=$digits
wait_flag=()
if [ "${1:-}" = "--wait" ]; then wait_flag=(--wait); shift; fi

here=$(cd "$(dirname "$0")" && pwd)
if [ -n "${HELISYNTH:-}" ]; then
  [ -f "$HELISYNTH" ] && [ -x "$HELISYNTH" ] ||
    die "HELISYNTH=$HELISYNTH is not an executable file: set HELISYNTH to the helisynth binary"
elif [ -x "$here/../build/helisynth" ]; then
  HELISYNTH="$here/../build/helisynth"
elif HELISYNTH=$(type -P helisynth); then
  :
else
  die "no helisynth binary: HELISYNTH is not set, $(readlink -m "$here/../build/helisynth") does not exist and helisynth is not on PATH; build it (cmake --build build --target helisynth) or set HELISYNTH=/path/to/helisynth"
fi
HELISYNTH=$(readlink -f -- "$HELISYNTH")
export HELISYNTH
[ -f "$problem" ] || die "no problem file $problem"
problem=$(readlink -f -- "$problem")
case "$outdir" in *\\*) die "OUTDIR '$outdir' contains a backslash, which Slurm removes from --output paths: choose a folder without one" ;; esac
mkdir -p -- "$outdir"
outdir=$(readlink -f -- "$outdir")
case "$outdir" in *\\*) die "OUTDIR resolves to '$outdir', which contains a backslash (Slurm removes it from --output paths): choose a folder without one" ;; esac
logdir=${outdir//%/%%}  # Slurm's --output expands %A, %a, %j...; %% is a literal %

# Check the sweep arguments here (a bad key is exit 2 before any solve) rather than in N tasks.
# HELISYNTH_SUBCOMMAND=clear: a clearance campaign (PROBLEM is its certificate; the array's
# shards are `clear --shard`, merged the same way).
case "${HELISYNTH_SUBCOMMAND:-sweep}" in
  sweep|clear) ;;
  *) die "HELISYNTH_SUBCOMMAND must be sweep or clear, got '${HELISYNTH_SUBCOMMAND}'" ;;
esac
export HELISYNTH_SUBCOMMAND=${HELISYNTH_SUBCOMMAND:-sweep}
"$HELISYNTH" "$HELISYNTH_SUBCOMMAND" "$problem" --check "$@" >&2
extra=()
read -r -a extra <<<"${SWEEP_SBATCH_OPTS:-}"

rm -f -- "$outdir/sweep.jsonl"  # so that --wait can tell a merge that ran from one that was cancelled
array=$(sbatch --parsable "${extra[@]}" --array="0-$((n - 1))" --job-name=helisynth-sweep \
  --output="$logdir/slurm-%A_%a.out" "$here/sweep.sbatch" "$outdir" "$problem" "$@")
array=${array%%;*}
echo "sweep-slurm.sh: array job $array ($n tasks)" >&2
set +e
merge=$(sbatch --parsable "${extra[@]}" "${wait_flag[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --job-name=helisynth-merge --output="$logdir/merge-%j.out" "$here/slurm-merge.sh" "$outdir" "$n")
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
