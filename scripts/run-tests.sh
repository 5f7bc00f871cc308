#!/usr/bin/env bash
# Sets up, builds the dev preset (warnings are errors) and runs the whole test suite with CTest.
# Usage: scripts/run-tests.sh [--asan]   (--asan: AddressSanitizer + UBSan build and tests as well)
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
jobs=$(nproc)
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
cmake --preset dev >/dev/null
cmake --build --preset dev -j "$jobs"
ctest --preset dev
if [ "${1:-}" = "--asan" ]; then
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j "$jobs"
  ctest --preset asan -LE slow
fi
