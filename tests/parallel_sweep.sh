#!/usr/bin/env bash
# ctest: the README's GNU parallel one-liners, run as written (helisynth on PATH), against the
# single-process sweep. Form 1 runs the shards as local jobs (`parallel -j 2 ... ::: $(seq 0 3)`);
# form 2 is the host-list form with `-S 2/:` (":" is GNU parallel's name for the local host,
# reached without ssh) and --workdir. Each merge must equal `helisynth sweep` record by record
# (all but the timings). A missing `parallel` is a failure, not a skip (scripts/setup.sh installs it).
#
#   bash tests/parallel_sweep.sh BUILD/helisynth
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 HELISYNTH" >&2; exit 2; }
bin=$(readlink -f "$1")
src=$(cd "$(dirname "$0")/.." && pwd)
fail() { echo "parallel_sweep: FAIL: $*" >&2; exit 1; }
command -v parallel >/dev/null || fail "GNU parallel is not installed (scripts/setup.sh installs it)"
parallel --version 2>/dev/null | head -1 | grep -q "GNU parallel" ||
  fail "'parallel' is not GNU parallel (moreutils' parallel takes other arguments)"

work=$(mktemp -d /tmp/helisynth-parallel-test.XXXXXX)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bin" "$work/out" "$work/study"
ln -s "$bin" "$work/bin/helisynth"
export PATH=$work/bin:$PATH
cp "$src/problems/aerospace2023.json" "$work/P.json"
cp "$work/P.json" "$work/study/P.json"
cd "$work"

# The README's grid, smaller: 2 x 6 points with warm-start blocks of the default size.
vary=(--vary lmi.M1=0.05,0.2 --vary lmi.M2=0:0.3:6)
helisynth sweep P.json "${vary[@]}" -j 1 -o single.jsonl || fail "the single-process sweep failed"

# Form 1 (README): a workstation. (No --will-cite: run as the README shows it; GNU parallel
# prints its citation notice only when stderr is a terminal.)
timeout 300 parallel -j 2 helisynth sweep P.json "${vary[@]}" --shard {}/4 -j 1 -o out/shard-{}.jsonl ::: $(seq 0 3) ||
  fail "parallel -j 2 exited with $?"
helisynth merge out/shard-*.jsonl -o local.jsonl || fail "merge of the parallel -j 2 shards failed"

# Form 2 (README): a host list; ":" is this host, without ssh.
timeout 300 parallel -S 2/: --workdir "$work/study" \
  helisynth sweep P.json "${vary[@]}" --shard {}/4 -j 1 -o shard-{}.jsonl ::: $(seq 0 3) ||
  fail "parallel -S 2/: exited with $?"
helisynth merge study/shard-*.jsonl -o hosts.jsonl || fail "merge of the parallel -S shards failed"

python3 "$src/tests/same_sweep.py" 12 single.jsonl local.jsonl hosts.jsonl ||
  fail "a merged parallel sweep differs from the single-process sweep"
echo "parallel_sweep: PASS"
