#!/usr/bin/env bash
# Slow clients against `impulse live --serve`: 8 connections that each send a request one byte
# every second (inside the 2 s read timeout, so that alone never closes them) are shut down once
# they have been at it for the request deadline (10 s), while a client polling /api/stats is
# answered throughout. Before the deadline existed, 128 such connections held every connection
# thread for as long as they liked. Usage: tests/browser/test_trickle.sh path/to/impulse
#
# Each client times itself (bash's $EPOCHREALTIME, no process started per byte) and notes its
# longest pause between two bytes. A client that itself paused for 2 s or more (a machine so
# loaded that the shell was not scheduled for a second) was closed by the read timeout, which is
# right, and says nothing about the deadline: it is reported and not judged. The test once
# slept 1.5 s per byte with /usr/bin/sleep; on a loaded machine that took up to 1.8 s here
# (fork, exec, scheduling), and clients cut at 4 s and 7 s were read timeouts of pauses past 2 s.
# Exit 77 (skipped) when fewer than 4 clients kept their pauses under 2 s.
set -euo pipefail
impulse=$(readlink -f "$1")
. "$(dirname "$0")/serve.sh"
fail() { echo "test_trickle: $*" >&2; exit 1; }
serve_start "$impulse" --set output.height=200 || fail "the server did not come up"
request='GET /api/stats HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Padding: aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa\r\n\r\n'
# Microseconds of $EPOCHREALTIME, as an integer, into the variable named $1 (no subshell, so no
# process is started per byte).
now_us() { local t=${EPOCHREALTIME/[.,]/}; printf -v "$1" '%d' "$((10#$t))"; }
# One slow client: writes a byte a second for at most 40 s, then writes "lasted longest_pause"
# (microseconds, from its connection) to trickle.N. A write to a connection the server shut
# down fails (SIGPIPE is ignored), which ends the client.
trickle() {
    local text
    text=$(printf "$request")
    (
        trap '' PIPE
        exec 3<>"/dev/tcp/127.0.0.1/$port" || exit 0
        exec 4<> <(:)  # read -t on this pipe is a sleep without a new process
        local t0 last now pause=0
        now_us t0
        last=$t0
        for ((k = 0; k < ${#text}; ++k)); do
            now_us now
            ((now - last > pause)) && pause=$((now - last))
            printf '%s' "${text:k:1}" >&3 2>/dev/null || break
            last=$now
            ((now - t0 < 40000000)) || break
            read -r -t 1 -u 4 || true
        done
        now_us now
        echo "$((now - t0)) $pause" >"$work/trickle.$1.tmp"
        mv "$work/trickle.$1.tmp" "$work/trickle.$1"
    )
}
for i in 1 2 3 4 5 6 7 8; do trickle "$i" & done
# Meanwhile an ordinary client is answered every time.
for k in $(seq 24); do
    curl -sf -m 2 -o /dev/null "http://127.0.0.1:$port/api/stats" || fail "poll $k was not answered"
    sleep 0.5
done
wait_start=$SECONDS
while [ "$(ls "$work"/trickle.? 2>/dev/null | wc -l)" -lt 8 ] && [ $((SECONDS - wait_start)) -lt 40 ]; do sleep 0.5; done
judged=0 lasted=""
for i in 1 2 3 4 5 6 7 8; do
    [ -f "$work/trickle.$i" ] || fail "slow client $i was still connected after 50 s"
    read -r us pause <"$work/trickle.$i"
    t=$(printf '%d.%01d' $((us / 1000000)) $((us % 1000000 / 100000)))
    if ((pause >= 2000000)); then
        echo "test_trickle: slow client $i paused $((pause / 1000)) ms between two bytes, past the 2 s read timeout (a loaded machine); closed after $t s, not judged" >&2
        continue
    fi
    # Shut down 10-11 s after it connected (the watch scans every 0.5 s); the client notices at
    # its next write or two (1 s each).
    ((us >= 9900000 && us <= 16000000)) || fail "slow client $i lasted $t s (longest pause $((pause / 1000)) ms), expected 10-16 s (the request deadline)"
    judged=$((judged + 1))
    lasted="$lasted $t"
done
((judged >= 4)) || { echo "test_trickle: only $judged of 8 slow clients kept within the read timeout: skipped" >&2; exit 77; }
echo "test_trickle: $judged slow clients shut down after$lasted s; 24 polls answered"
