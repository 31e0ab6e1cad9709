#!/usr/bin/env bash
# Sets up (tools/setup.sh builds every target, the test binaries included), then runs the whole
# test suite with ctest. Extra arguments go to ctest (e.g. tools/test.sh -L engine).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
build="${BUILD_DIR:-build}"
ctest --test-dir "$build" --output-on-failure -j "$(nproc)" "$@"
