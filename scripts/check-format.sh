#!/usr/bin/env bash
# Fails when a tracked C++ file is not clang-format clean.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null; then echo "check-format: clang-format missing, skipped"; exit 0; fi
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || true)
[ ${#files[@]} -eq 0 ] && exit 0
clang-format --dry-run -Werror "${files[@]}"
echo "check-format: ${#files[@]} files clean"
