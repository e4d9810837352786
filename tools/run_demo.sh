#!/usr/bin/env bash
# README command 1: install what is missing, build, run `preflight demo` on the built-in A320.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
bash tools/build.sh preflight   # only what the demo needs (the tests build with command 2)
./build/tools/preflight demo --out out/demo --timings
