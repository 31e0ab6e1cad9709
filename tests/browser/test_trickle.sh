#!/usr/bin/env bash
# Slow clients against `impulse live --serve`: 8 connections that each send a request one byte
# every 1.5 s (inside the 2 s read timeout, so that alone never closes them) are shut down once
# they have been at it for the request deadline (10 s), while a client polling /api/stats is
# answered throughout. Before the deadline existed, 128 such connections held every connection
# thread for as long as they liked. Usage: tests/browser/test_trickle.sh path/to/impulse
set -euo pipefail
impulse=$(readlink -f "$1")
. "$(dirname "$0")/serve.sh"
fail() { echo "test_trickle: $*" >&2; exit 1; }
serve_start "$impulse" --set output.height=200 || fail "the server did not come up"
request='GET /api/stats HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n'
# One slow client: writes a byte every 1.5 s for at most 40 s and prints how long its
# connection lasted (a write to a connection the server shut down fails, or SIGPIPE ends it).
trickle() {
    local start=$SECONDS text
    text=$(printf "$request")
    (
        trap '' PIPE
        exec 3<>"/dev/tcp/127.0.0.1/$port" || exit 0
        for ((k = 0; k < ${#text} && SECONDS - start < 40; ++k)); do
            printf '%s' "${text:k:1}" >&3 2>/dev/null || break
            sleep 1.5
        done
    )
    echo $((SECONDS - start)) >"$work/trickle.$1"
}
for i in 1 2 3 4 5 6 7 8; do trickle "$i" & done
# Meanwhile an ordinary client is answered every time.
for k in $(seq 24); do
    curl -sf -m 2 -o /dev/null "http://127.0.0.1:$port/api/stats" || fail "poll $k was not answered"
    sleep 0.5
done
wait_start=$SECONDS
while [ "$(ls "$work"/trickle.* 2>/dev/null | wc -l)" -lt 8 ] && [ $((SECONDS - wait_start)) -lt 40 ]; do sleep 0.5; done
for i in 1 2 3 4 5 6 7 8; do
    [ -f "$work/trickle.$i" ] || fail "slow client $i was still connected after 50 s"
    t=$(cat "$work/trickle.$i")
    # Shut down at 10-11 s; the client notices at its next write or two (1.5 s each).
    [ "$t" -ge 9 ] && [ "$t" -le 16 ] || fail "slow client $i lasted $t s, expected about 10-14 s (the request deadline)"
done
echo "test_trickle: 8 slow clients shut down after $(cat "$work"/trickle.* | sort -n | head -1)-$(cat "$work"/trickle.* | sort -n | tail -1) s; 24 polls answered"
