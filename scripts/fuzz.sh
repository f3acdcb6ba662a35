#!/usr/bin/env bash
# Runs each libFuzzer target (fuzz/) for TIME seconds (default 60), one after the other:
#   bash scripts/fuzz.sh 300
# Builds build-fuzz/ with clang-14 and -DHELISYNTH_FUZZ=ON first. The committed corpus
# (fuzz/corpus/<target>) seeds a working copy in build-fuzz/corpus/<target>, so the repository
# is not modified; a crashing input is written to build-fuzz/artifacts/<target>/ and the script
# exits 1 (turn it into a test in tests/test_hardening.cpp).
set -euo pipefail
cd "$(dirname "$0")/.."
time_per_target="${1:-60}"
jobs="${FUZZ_BUILD_JOBS:-2}"

bash scripts/setup.sh --fuzz >/dev/null
if [ ! -f build-fuzz/CMakeCache.txt ]; then
  CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DHELISYNTH_FUZZ=ON -DBUILD_TESTING=OFF -DHELISYNTH_BUILD_BENCH=OFF >/dev/null
fi
cmake --build build-fuzz -j "$jobs" --target fuzz_problem fuzz_certificate fuzz_verify fuzz_sweep_merge fuzz_sweep_resume

status=0
for target in problem certificate verify sweep_merge sweep_resume; do
  corpus="build-fuzz/corpus/$target"
  artifacts="build-fuzz/artifacts/$target"
  mkdir -p "$corpus" "$artifacts"
  cp -n fuzz/corpus/"$target"/* "$corpus"/
  echo "fuzz.sh: fuzz_$target for ${time_per_target}s" >&2
  if ! ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      build-fuzz/fuzz/fuzz_"$target" "$corpus" -max_total_time="$time_per_target" \
      -max_len=65536 -timeout=30 -rss_limit_mb=2048 -artifact_prefix="$artifacts/" \
      -print_final_stats=1 2> "build-fuzz/fuzz_$target.log"; then
    echo "fuzz.sh: fuzz_$target FOUND A CRASH: see $artifacts/ and build-fuzz/fuzz_$target.log" >&2
    status=1
  fi
  grep -E "^stat::number_of_executed_units|^stat::new_units_added" "build-fuzz/fuzz_$target.log" \
    | sed "s/^/fuzz.sh: fuzz_$target /" >&2 || true
done
exit "$status"
