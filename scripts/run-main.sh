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
# Main job: the model of the built-in two-segment robot SV2 at a bent configuration.
exec "$bin" model --robot sv2 --q 0.3,-0.1,-0.002,0.2,0.1 --qdot 0.1,0,0,0.2,0
