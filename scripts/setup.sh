#!/usr/bin/env bash
# Installs the Debian 12 packages softshape needs, when they are missing. Idempotent.
# Usage: scripts/setup.sh            (needs root or sudo for apt-get)
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libsundials-dev libyaml-cpp-dev libcli11-dev libfmt-dev libspdlog-dev libnlopt-cxx-dev
  nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev libceres-dev
  python3 python3-numpy python3-matplotlib python3-pytest python3-pandas
)
# Optional parts, installed when available: OpenCV for rendering and tip tracking (docs/tracking.md)
# and ffmpeg for GIF output, pybind11 and the Python headers for the Python module
# (docs/python.md), libmatio for `softshape export --mat` and SciPy to read the .mat files back in
# the tests, three.js for the HTML viewer and Chromium with its driver and Selenium to test it
# headless (docs/visualisation.md), Open MPI for `--mpi` campaigns (docs/scaling.md), MuJoCo for
# the side-by-side simulation benchmark (docs/performance.md).
optional=(libopencv-dev ffmpeg pybind11-dev python3-dev libmatio-dev python3-scipy
  libjs-three chromium chromium-driver python3-selenium openmpi-bin libopenmpi-dev libmujoco-dev)

missing=()
for p in "${packages[@]}" "${optional[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} required and ${#optional[@]} optional packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# Required packages must install; optional ones may fail without stopping the build.
req_missing=()
for p in "${missing[@]}"; do
  for r in "${packages[@]}"; do [ "$p" = "$r" ] && req_missing+=("$p"); done
done
if [ ${#req_missing[@]} -gt 0 ]; then
  $SUDO apt-get install -y -qq --no-install-recommends "${req_missing[@]}"
fi
for p in "${optional[@]}"; do
  if [[ " ${missing[*]} " == *" $p "* ]]; then
    $SUDO apt-get install -y -qq --no-install-recommends "$p" || echo "setup: optional $p not installed"
  fi
done
