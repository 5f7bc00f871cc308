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
# Main job: the thesis's SI experiment (six controllers, single set-point) on the built-in SV2 digital
# twin: prints the results table (layout of the thesis's Tables IV–VII) and writes tables, logs and
# PNG plots to runs/ (replacing the results of an earlier run).
exec "$bin" experiment SI --robot sv2 --out runs --force
