#!/usr/bin/env bash
# Soak of `impulse live --serve`: a session of SECONDS (default 600) under the load of
# tests/browser/live_load.cpp (16 idle sockets, CLIENTS polling clients, default 10), the engine
# capped at 50000 collisions/s and the statistics reset every 5 s, so that the RSS measures the
# server alone (the statistics themselves are of fixed size too). Frames and statistics are still made all the time (the engine moves). Prints RSS every 10 s; fails when it grows by more than 8 MiB after a 120 s warm-up.
# Usage: tools/bench_live_soak.sh [SECONDS] [CLIENTS]   (after a build into build/)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
clients=${2:-10}
impulse=build/tools/impulse
load=build/tests/live_load
. tests/browser/serve.sh
serve_start "$impulse" --set output.height=300 || { echo "bench_live_soak: the server did not come up" >&2; exit 1; }
warmup=120
[ "$seconds" -lt 240 ] && warmup=$((seconds / 2))
code=0
"$load" "$port" --soak "$seconds" --pid "$server" --idle 16 --clients "$clients" --pause-ms 100 \
    --rate-cap 50000 --reset-every 5 --sample 10 --warmup "$warmup" --rss-max-growth 8 || code=$?
curl -sf -m 10 -X POST --data-binary '{"command":"quit"}' "http://127.0.0.1:$port/api/command" >/dev/null || code=1
wait "$server" || code=1
server=""
exit "$code"
