#!/usr/bin/env bash
# Sets up (tools/setup.sh), then runs the embedded default scene, the paper's hopper, into out/.
# Extra arguments go to `impulse run` (e.g. tools/demo.sh --events 500000).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh
build="${BUILD_DIR:-build}"
# --force: running the demo again replaces its own previous out/ (only the files a run writes).
"$build/tools/impulse" run --out out --force "$@"
