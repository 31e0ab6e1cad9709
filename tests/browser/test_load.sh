#!/usr/bin/env bash
# `impulse live --serve` under hostile load over loopback (tests/browser/live_load.cpp): 16 idle
# sockets held open (silent, half a request, an idle keep-alive; reopened whenever the server
# closes one) and 50 clients each asking for a frame and the statistics every 100 ms. Checked:
# /api/stats answers at p95 under 0.5 s, every request is answered, and the engine keeps at
# least half the rate it has unloaded (measured just before and just after). Then the server
# still quits cleanly. About 20 s (40 s when the first round fails and a second is run).
# Usage: tests/browser/test_load.sh path/to/impulse path/to/live_load [live_load options]
set -euo pipefail
impulse=$(readlink -f "$1")
load=$(readlink -f "$2")
shift 2
. "$(dirname "$0")/serve.sh"
fail() { echo "test_load: $*" >&2; exit 1; }
serve_start "$impulse" --set output.height=300 || fail "the server did not come up"
# Warm-up of the engine itself (the first collisions of a fresh hopper are not typical).
sleep 2
# One more round when the first fails: the machine is shared (CI runs other work beside it), and
# a burst of someone else's load during the measured 10 s is not the server's doing. Two rounds
# in a row failing is. Every round prints its figures.
code=0
for round in 1 2; do
    code=0
    "$load" "$port" --idle 16 --clients 50 --pause-ms 100 --warmup 3 --seconds 10 --p95-max 0.5 --rate-min 0.5 "$@" || code=$?
    [ "$code" = 0 ] && break
    [ "$round" = 1 ] && echo "test_load: round 1 failed, one more round" >&2
done
curl -sf -m 10 -X POST --data-binary '{"command":"quit"}' "http://127.0.0.1:$port/api/command" >/dev/null ||
    fail "quit after the load was not answered"
wait "$server" || fail "the server did not exit 0 after quit"
server=""
[ "$code" = 0 ] || fail "the load test failed (figures above)"
echo "test_load: 16 idle sockets + 50 polling clients: stats p95 under 0.5 s, engine at least half its rate"
