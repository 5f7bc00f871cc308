#!/usr/bin/env bash
# Sets up, builds the release preset and runs the main job on the built-in digital twin.
# Usage: scripts/run-main.sh [extra softshape arguments]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target softshape
bin=build/release/apps/softshape/softshape
if [ $# -gt 0 ]; then exec "$bin" "$@"; fi
mkdir -p runs
# Main job (until the experiment campaign lands): the model of the built-in two-segment robot SV2 at
# a bent configuration, then a closed-loop PID+ run that regulates the passive segment S2 to
# q̄_u = (0.3, 0) rad through the underactuated reference, with its log in runs/.
"$bin" model --robot sv2 --q 0.3,-0.1,-0.002,0.2,0.1 --qdot 0.1,0,0,0.2,0
exec "$bin" simulate --robot sv2 --controller pidplus --gains kp=10,kd=1,ki=5 --passive-target 0.3,0 \
  --duration 10 --out runs/sv2_pidplus.csv
