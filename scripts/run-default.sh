#!/usr/bin/env bash
# The main job on the bundled default problem, problems/near-hover.json: the sound form of LMI (31)
# (MODEL.md 4b) over a body-rate box and an attitude box derived from the paper's airframe, and a
# near-hover scenario whose replay stays inside both. Set up and build, synthesise the observer
# gains, then verify the certificate (LMI re-proven with rounding bounds, M2 and delta re-derived
# from the airframe, closed loop replayed inside the certified boxes).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
build/helisynth synth problems/near-hover.json -o out/near-hover.cert.json
build/helisynth verify out/near-hover.cert.json
