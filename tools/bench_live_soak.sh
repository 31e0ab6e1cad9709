#!/usr/bin/env bash
# Soak of `impulse live --serve`: a session of SECONDS (default 600) under the load of
# tests/browser/live_load.cpp (16 idle sockets, CLIENTS polling clients, default 10), the engine
# capped at 50000 collisions/s and the statistics reset every 5 s, so that what they hold stays
# bounded (they still grow with the collisions measured until they stream): any growth of the
# RSS is the server's. Frames and statistics are still made all the time (the engine moves). Prints RSS every 10 s; fails when it grows by more than 8 MiB after a 120 s warm-up.
# Usage: tools/bench_live_soak.sh [SECONDS] [CLIENTS]   (after a build into build/)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-600}
clients=${2:-10}
impulse=build/tools/impulse
load=build/tests/live_load
work=$(mktemp -d /tmp/impulse-soak.XXXXXX)
port=$((20000 + RANDOM % 20000))
server=""
cleanup() {
    [ -n "$server" ] && kill "$server" 2>/dev/null || true
    rm -rf "$work"
}
trap cleanup EXIT
"$impulse" live --serve "127.0.0.1:$port" --out "$work/live" -q --set output.height=300 &
server=$!
for _ in $(seq 100); do curl -sf -o /dev/null "http://127.0.0.1:$port/api/stats" 2>/dev/null && break; sleep 0.1; done
warmup=120
[ "$seconds" -lt 240 ] && warmup=$((seconds / 2))
code=0
"$load" "$port" --soak "$seconds" --pid "$server" --idle 16 --clients "$clients" --pause-ms 100 \
    --rate-cap 50000 --reset-every 5 --sample 10 --warmup "$warmup" --rss-max-growth 8 || code=$?
curl -sf -m 10 -X POST --data-binary '{"command":"quit"}' "http://127.0.0.1:$port/api/command" >/dev/null || code=1
wait "$server" || code=1
server=""
exit "$code"
