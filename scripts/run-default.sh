#!/usr/bin/env bash
# The main job on the bundled default problem, problems/certified.json (M2 from the airframe
# over a body-rate box, the replay inside it): set up and build, synthesise the observer gains,
# then verify the certificate (LMI re-proven with rounding bounds, LMI data re-derived from the
# airframe, closed loop replayed inside the certified box).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
mkdir -p out
build/helisynth synth problems/certified.json -o out/certified.cert.json
build/helisynth verify out/certified.cert.json
