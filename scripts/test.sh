#!/usr/bin/env bash
# Sets up (if needed), builds the binary and the tests (with --bench also the benchmarks) and runs
# the whole test suite with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --tests "$@"
ctest --test-dir build --output-on-failure -j "$(nproc)" --timeout 600
