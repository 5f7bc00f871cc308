#!/bin/sh
# package_test.sh <build dir> <source dir> <work dir> <CXX flags> <linker flags>
# Installs the build tree into a temporary prefix, moves the installed tree elsewhere (it must not
# depend on its prefix), builds examples/cpp against it twice — with find_package(softshape) and
# with pkg-config — and runs both programs and the installed CLI.
set -eu
build=$1
src=$2
work=$3
cxxflags=$4
ldflags=$5
rm -rf "$work"
mkdir -p "$work"
cmake --install "$build" --prefix "$work/staged" >"$work/install.log"
mv "$work/staged" "$work/prefix"
prefix=$work/prefix
for f in lib/cmake/softshape/softshapeConfig.cmake lib/cmake/softshape/softshapeConfigVersion.cmake \
         lib/cmake/softshape/softshapeTargets.cmake lib/pkgconfig/softshape.pc \
         include/softshape/dynamics/dynamics.hpp include/softshape/core/version_config.hpp \
         share/softshape/python/plot_experiment.py share/softshape/robots/sv2.yaml bin/softshape; do
  [ -e "$prefix/$f" ] || { echo "package_test: $f not installed" >&2; exit 1; }
done
# find_package(softshape) and softshape::softshape.
cmake -S "$src/examples/cpp" -B "$work/cmake-consumer" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_FLAGS="$cxxflags" -DCMAKE_EXE_LINKER_FLAGS="$ldflags" \
  >"$work/cmake-consumer.log" 2>&1 || { cat "$work/cmake-consumer.log"; exit 1; }
cmake --build "$work/cmake-consumer" >"$work/cmake-build.log" 2>&1 ||
  { cat "$work/cmake-build.log"; exit 1; }
"$work/cmake-consumer/softshape_example"
# pkg-config.
export PKG_CONFIG_PATH="$prefix/lib/pkgconfig"
pkg-config --exists softshape || { echo "package_test: pkg-config does not find softshape" >&2; exit 1; }
# shellcheck disable=SC2046  # the flags are words
c++ $cxxflags "$src/examples/cpp/main.cpp" -o "$work/pc-consumer" $(pkg-config --cflags --libs softshape) \
  $ldflags || exit 1
"$work/pc-consumer"
# The installed CLI runs.
"$prefix/bin/softshape" --version
# The Python module, when this build has it, imports from the relocated prefix's site-packages.
init=$(find "$prefix" -path '*/softshape/__init__.py' | head -n 1)
if [ -n "$init" ]; then
  site=$(dirname "$(dirname "$init")")
  PYTHONPATH="$site" /usr/bin/python3 -c \
    'import softshape; r = softshape.Robot("sv2"); assert r.nq == 5; print("python module", softshape.version(), "from", softshape.__file__)'
fi
echo "package_test: installed, relocated, built and ran against $prefix"
rm -rf "$work"  # about 0.5 GB of static libraries with debug information
