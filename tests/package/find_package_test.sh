#!/usr/bin/env bash
# ctest package/FindPackageConsumer: installs this build (cmake --install) into a fresh prefix and
# builds and runs tests/package/consumer, a separate CMake project that does
# find_package(preflight) and links preflight::inspect (robot_side) and preflight::scenarios
# (harness_side). Usage: find_package_test.sh BUILD_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
build=$1 src=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/preflight"
test -f "$work/prefix/include/preflight/inspect/cloud/fuselage_inspector.h"
cmake -S "$src/tests/package/consumer" -B "$work/build" -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log"
cmake --build "$work/build" -j2 > "$work/build.log"
"$work/build/robot_side"
"$work/build/harness_side"
echo "installed package used by a separate project: ok"
