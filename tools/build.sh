#!/usr/bin/env bash
# Configures and builds preflight (Release) into ./build. Used by the two README commands.
# `build.sh` builds everything (tests and benchmarks); `build.sh preflight` only the CLI (the demo).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
if [ $# -gt 0 ]; then
  cmake --build build -j"$jobs" --target "$@"
else
  cmake --build build -j"$jobs"
fi
