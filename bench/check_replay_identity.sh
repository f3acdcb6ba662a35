#!/bin/sh
# The replay's output must not change with its speed (issue 16, item 5): runs `simulate --csv`
# (every value printed %.17g) and `simulate --json` with two helisynth binaries on five cases
# and compares the files byte for byte: paper-gains-replay at 1 ms samples and as given (0.5 ms),
# near-hover (certified by the first binary), rk4 at 0.5 ms (its step check at 1e-4, which that
# step passes), and the quadratic law.
# Usage: bench/check_replay_identity.sh OLD_HELISYNTH NEW_HELISYNTH [WORKDIR]
set -eu
old=$1 new=$2
dir=${3:-$(mktemp -d)}
root=$(cd "$(dirname "$0")/.." && pwd)
paper=$root/problems/paper-gains-replay.json
/usr/bin/python3 - "$paper" "$dir/paper-1ms.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p["scenario"]["step"] = 0.001
json.dump(p, open(sys.argv[2], "w"), indent=1)
PY
"$old" synth "$root/problems/near-hover.json" -o "$dir/near-hover.cert.json" -q
status=0
run_case() {  # NAME ARGS...
  name=$1; shift
  for who in old new; do
    bin=$old; [ $who = new ] && bin=$new
    "$bin" simulate "$@" --csv "$dir/$name.$who.csv" --json -q > "$dir/$name.$who.json" || true
  done
  if cmp -s "$dir/$name.old.csv" "$dir/$name.new.csv" && cmp -s "$dir/$name.old.json" "$dir/$name.new.json"; then
    echo "$name: identical ($(wc -l < "$dir/$name.new.csv") CSV lines)"
  else
    echo "$name: DIFFERENT"; status=1
  fi
}
run_case paper-1ms "$dir/paper-1ms.json"
run_case paper-as-given "$paper"
run_case near-hover "$root/problems/near-hover.json" --cert "$dir/near-hover.cert.json"
run_case paper-rk4 "$paper" --integrator rk4 --rtol 1e-4 --atol 1e-4
run_case paper-quadratic "$dir/paper-1ms.json" --law quadratic
exit $status
