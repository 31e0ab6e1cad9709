#!/usr/bin/env bash
# Installs what is missing and builds only the `impulse` program (tools/setup.sh; the test
# binaries are tools/test.sh's), then runs the embedded default scene, the paper's hopper, into
# out/. Each step says what it does and how long it took. Extra arguments go to `impulse run`
# (e.g. tools/demo.sh --events 500000).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${BUILD_DIR:-build}"
start=$SECONDS
step() { echo "demo: $* ($((SECONDS - start)) s so far)" >&2; }

step "installing missing packages, configuring and building the impulse program into $build/"
BUILD_TARGETS=impulse tools/setup.sh
step "built $build/tools/impulse"
step "running the default scene (the paper's hopper, opening 9 d, 2e6 collisions) into out/"
# --force: running the demo again replaces its own previous out/ (only the files a run writes).
"$build/tools/impulse" run --out out --force "$@"
step "done: out/movie.mp4, out/impulse.png, out/summary.json"
