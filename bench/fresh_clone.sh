#!/usr/bin/env bash
# The README's set-up commands timed on a fresh clone with a cold compiler cache (issue 18 item 3):
#   bash bench/fresh_clone.sh [REPO [REF]] [--test]
# clones REPO (default: this repository) at REF (default: HEAD) into a new mktemp folder, runs
# `bash scripts/run-default.sh` there with CCACHE_DISABLE=1 and, with --test, then
# `bash scripts/test.sh`, and prints the wall time of each and the CPU time of every compile and
# link (g++ wrapped by /usr/bin/time through CXX), slowest first. Packages already installed are
# not reinstalled (setup.sh is idempotent), so on this machine the times are the builds' and runs'.
# The clone is removed at the end.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
repo="$here" ref=HEAD with_test=0
args=()
for a in "$@"; do
  case "$a" in
    --test) with_test=1 ;;
    *) args+=("$a") ;;
  esac
done
[ ${#args[@]} -ge 1 ] && repo="${args[0]}"
[ ${#args[@]} -ge 2 ] && ref="${args[1]}"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
git clone --quiet "$repo" "$work/src"
git -C "$work/src" checkout --quiet "$ref"
mkdir -p "$work/bin"
cat > "$work/bin/g++" <<EOF
#!/bin/bash
out=?
prev=
for a in "\$@"; do [ "\$prev" = -o ] && out="\$a"; prev="\$a"; done
exec /usr/bin/time -a -o "$work/tu.log" -f "%U %S %e \$out" /usr/bin/g++ "\$@"
EOF
chmod +x "$work/bin/g++"
: > "$work/tu.log"

cd "$work/src"
export CCACHE_DISABLE=1 CXX="$work/bin/g++"
t0=$(date +%s.%N)
bash scripts/run-default.sh > "$work/run-default.log" 2>&1
t1=$(date +%s.%N)
echo "run-default.sh: $(echo "$t1 - $t0" | bc) s wall ($(tail -1 "$work/run-default.log"))"
cp "$work/tu.log" "$work/tu-run-default.log"
if [ "$with_test" = 1 ]; then
  : > "$work/tu.log"
  bash scripts/test.sh > "$work/test.log" 2>&1 || true
  t2=$(date +%s.%N)
  echo "test.sh after it: $(echo "$t2 - $t1" | bc) s wall ($(grep -E 'tests passed|tests failed' "$work/test.log" | tail -1))"
fi
logs=("$work/tu-run-default.log")
[ "$with_test" = 1 ] && logs+=("$work/tu.log")
for f in "${logs[@]}"; do
  [ -s "$f" ] || continue
  echo "== $(basename "$f"): $(wc -l < "$f") compiles/links, CPU $(awk '{s += $1 + $2} END {printf "%.1f", s}' "$f") s; slowest:"
  awk '{printf "%7.1f s  %s\n", $1 + $2, $4}' "$f" | sort -rn | head -25
done
