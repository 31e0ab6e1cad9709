#!/usr/bin/env bash
# The JSON API of `impulse live --serve` over loopback: every command, every class of bad request
# (each a 4xx with a message, changing nothing), two clients at once, and a clean stop on quit
# and on SIGINT. Usage: tests/browser/test_api.sh path/to/impulse
set -euo pipefail
impulse=$(readlink -f "$1")
. "$(dirname "$0")/serve.sh"
fail() { echo "test_api: $*" >&2; exit 1; }
start() { serve_start "$impulse" --set output.height=300 || fail "the server did not come up"; }
# post BODY EXPECTED_STATUS: prints the reply.
post() {
    local out status
    out=$(curl -s -w '\n%{http_code}' -X POST --data-binary "$1" "http://127.0.0.1:$port/api/command")
    status=${out##*$'\n'}
    [ "$status" = "$2" ] || fail "POST $1: status $status, expected $2 (${out%$'\n'*})"
    echo "${out%$'\n'*}"
}
stat() { curl -sf "http://127.0.0.1:$port/api/stats" | grep -o "\"$1\": [^,]*" | head -1 | sed 's/.*: //'; }

start
# Every command.
post '{"command":"pause"}' 200 | grep -q paused || fail "pause"
[ "$(stat running)" = "false" ] || fail "pause did not stop the run"
e1=$(stat event); sleep 0.3; [ "$(stat event)" = "$e1" ] || fail "events went on while paused"
post '{"command":"run"}' 200 | grep -q running || fail "run"
# Waits for the run to go on (up to 10 s) rather than for a fixed time a loaded machine may not keep.
t0=$SECONDS; while [ "$(stat event)" = "$e1" ] && [ $((SECONDS - t0)) -lt 10 ]; do sleep 0.1; done
[ "$(stat event)" != "$e1" ] || fail "run did not go on within 10 s"
post '{"command":"rate","value":20000}' 200 >/dev/null; [ "$(stat rate_cap)" = "20000.0" ] || fail "rate"
# Measured against the time that really passed between the two readings (a loaded machine can
# stretch "sleep 1"), with one second's worth of slack for the windows in flight.
t1=$(date +%s%N); e1=$(stat event); sleep 1; e2=$(stat event); t2=$(date +%s%N)
allowed=$(awk -v dt="$((t2 - t1))" 'BEGIN { printf "%d", 20000 * (dt / 1e9 + 1) }')
[ $((e2 - e1)) -le "$allowed" ] ||
    fail "the rate cap of 20000/s let $((e2 - e1)) collisions through in $(((t2 - t1) / 1000000)) ms"
post '{"command":"rate","value":0}' 200 >/dev/null
for kv in "hopper.opening 10" "hopper.sieve_reflect 0.5" "physics.restitution 0.85" "physics.gravity 1.2" "physics.wall_tangential 0.95"; do
    set -- $kv
    post "{\"command\":\"set\",\"key\":\"$1\",\"value\":$2}" 200 | grep -q "ok: $1" || fail "set $1"
done
[ "$(stat opening)" = "10.0" ] && [ "$(stat sieve_reflect)" = "0.5" ] && [ "$(stat restitution)" = "0.85" ] &&
    [ "$(stat gravity)" = "1.2" ] || fail "the parameters set are not what stats reports"
post '{"command":"reset"}' 200 | grep -q reset || fail "reset"
post '{"command":"save","file":"mine.live"}' 200 | grep -q saved || fail "save"
[ -s "$work/live/mine.live" ] || fail "save wrote nothing"
post '{"command":"frame"}' 200 | grep -q wrote || fail "frame"
ls "$work"/live/frame-*.png >/dev/null || fail "frame wrote nothing"
curl -sf -o "$work/f.png" "http://127.0.0.1:$port/frame.png"
[ "$(head -c 8 "$work/f.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "/frame.png is not a PNG"
curl -sf -o "$work/page.html" "http://127.0.0.1:$port/"
grep -q "<title>impulse live</title>" "$work/page.html" || fail "the page"
if grep -qE '<script src=|<link [^>]*href=|@import|url\(http' "$work/page.html"; then fail "the page loads external resources"; fi

# Bad requests: 4xx, a message, and nothing changed.
before=$(stat opening)
post '{"command":"fly"}' 400 | grep -q "unknown command" || fail "unknown command"
post '{"command":"set","key":"hopper.opening","value":"wide"}' 400 | grep -q "must be a number" || fail "non-number"
post '{"command":"set","key":"physics.restitution","value":3}' 400 | grep -q "restitution" || fail "out of range"
post '{"command":"set","key":"hopper.opening","value":2}' 400 >/dev/null || fail "impossible opening"
post '{"command":"set","key":"particles.count","value":3}' 400 | grep -q "cannot be changed" || fail "fixed key"
post '{"command":"set","value":3' 400 | grep -q "malformed JSON" || fail "malformed JSON"
post 'not json' 400 | grep -q "malformed JSON" || fail "not JSON"
post '{"command":"run","speed":2}' 400 | grep -q "unknown field" || fail "unknown field"
post '{"command":"save","file":"../escape"}' 400 | grep -q "plain file name" || fail "path in file"
post "{\"command\":\"run\",\"key\":\"$(head -c 6000 /dev/zero | tr '\0' a)\"}" 413 | grep -q "too large" || fail "oversized body"
[ "$(curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$port/nothing")" = 404 ] || fail "404"
# Hostile JSON: strict RFC 8259 (nlohmann-json). Numbers JSON does not have (hex was read as 16
# by strtod), bad or cut-off escapes, lone surrogates, bytes that are not UTF-8, a field given
# twice (which one would win?), comments, trailing commas or text, nested values: all 400.
g_before=$(stat gravity)
for bad in '{"command":"set","key":"physics.gravity","value":0x10}' \
           '{"command":"set","key":"physics.gravity","value":+1}' \
           '{"command":"set","key":"physics.gravity","value":.5}' \
           '{"command":"set","key":"physics.gravity","value":1.}' \
           '{"command":"set","key":"physics.gravity","value":01}' \
           '{"command":"set","key":"physics.gravity","value":NaN}' \
           '{"command":"set","key":"physics.gravity","value":Infinity}' \
           '{"command":"set","key":"physics.gravity","value":1e999}' \
           '{"command":"set","key":"physics.gravity","value":2,}' \
           '{"command":"set","key":"physics.gravity","value":2} x' \
           '{"command":"set","key":"physics.gravity",/* c */"value":2}' \
           "{'command':'run'}" \
           '{"command":"r\x75n"}' \
           '{"command":"r\u07"}' \
           '{"command":"\ud800"}' \
           '{"command":"run","command":"quit"}' \
           '{"command":{"name":"run"}}' \
           '{"command":"run","file":null}' \
           '["run"]' \
           ''; do
    post "$bad" 400 | grep -q "malformed JSON\|must be a string\|missing \"command\"" || fail "hostile JSON accepted: $bad"
done
post "$(printf '{"command":"save","file":"\xff\xfe"}')" 400 | grep -q "malformed JSON" || fail "invalid UTF-8 accepted"
post "$(printf '{"command":"r\tun"}')" 400 | grep -q "malformed JSON" || fail "a raw control character in a string accepted"
[ "$(stat gravity)" = "$g_before" ] || fail "a hostile request changed the gravity to $(stat gravity)"
# ... while what JSON allows is read as JSON means it: \u escapes, exponents, whitespace.
post '{"command":"\u0070ause"}' 200 | grep -q paused || fail "a \\u escape was not decoded"
post ' { "command" : "set" , "key" : "physics.gravity" , "value" : 1.25E0 } ' 200 >/dev/null || fail "valid JSON refused"
[ "$(stat gravity)" = "1.25" ] || fail "gravity 1.25E0 read as $(stat gravity)"
post '{"command":"set","key":"physics.gravity","value":1.2}' 200 >/dev/null
post '{"command":"run"}' 200 >/dev/null
# The body limit holds for a chunked body too (413; it was read whole and answered 400), and a
# small chunked body is read as any other.
# (From standard input, so curl cannot know the size and sends it chunked; valid JSON, which was
# run as a command.)
{ printf '{"command":"pause","file":"'; head -c 10000000 /dev/zero | tr '\0' a; printf '"}'; } > "$work/big"
code=$(curl -s -o "$work/big.out" -w '%{http_code}' -H 'Transfer-Encoding: chunked' -H 'Content-Type: application/json' \
       --data-binary @- "http://127.0.0.1:$port/api/command" < "$work/big" || true)
[ "$code" = 413 ] || fail "a 10 MB chunked body: status $code, expected 413"
grep -q "too large" "$work/big.out" || fail "a 10 MB chunked body: $(head -c 200 "$work/big.out")"
[ "$(stat running)" = "true" ] || fail "the 10 MB chunked body was run as a command"
out=$(curl -s -w '\n%{http_code}' -H 'Transfer-Encoding: chunked' --data-binary '{"command":"run"}' "http://127.0.0.1:$port/api/command")
[ "${out##*$'\n'}" = 200 ] || fail "a small chunked body: $out"
# Idle sockets: 16 connections left silent, with half a request, or kept alive after one answer
# cannot hold the server: the statistics still come within 2 s, and each idle socket is closed
# by the server within a few seconds.
idle=()
for k in $(seq 16); do
    exec {fd}<>"/dev/tcp/127.0.0.1/$port"
    case $((k % 3)) in
        1) printf 'GET /api/stats HTTP/1.1\r\nHost: x\r\n' >&"$fd" ;;
        2) printf 'GET /api/stats HTTP/1.1\r\nHost: x\r\n\r\n' >&"$fd" ;;
    esac
    idle+=("$fd")
done
sleep 0.5
t0=$(date +%s%N)
curl -sf -m 2 -o /dev/null "http://127.0.0.1:$port/api/stats" || fail "with 16 idle sockets open, stats did not answer within 2 s"
echo "test_api: stats with 16 idle sockets open: $(( ($(date +%s%N) - t0) / 1000000 )) ms"
for fd in "${idle[@]}"; do
    # The server closes it: reading gets end of file (after the answer, for the keep-alive ones).
    timeout 10 cat <&"$fd" >/dev/null || fail "an idle socket was still open after 10 s"
    exec {fd}<&-
done
[ "$(stat opening)" = "$before" ] || fail "a bad request changed the opening"
if [ -e "$work/escape" ]; then fail "a bad file name was written"; fi

# Two clients at once, each fetching frames and statistics while the other does.
client() { for _ in $(seq 15); do curl -sf -o /dev/null "http://127.0.0.1:$port/frame.png" && curl -sf -o /dev/null "http://127.0.0.1:$port/api/stats" || return 1; done; }
client & c1=$!; client & c2=$!
wait $c1 || fail "client 1 failed"; wait $c2 || fail "client 2 failed"

# quit stops it cleanly (exit 0); SIGINT too (exit 130).
post '{"command":"quit"}' 200 >/dev/null
wait "$server" || fail "the server did not exit 0 after quit"
server=""
start
kill -INT "$server"
set +e; wait "$server"; code=$?; set -e
server=""
[ "$code" = 130 ] || fail "SIGINT: exit $code, expected 130"
echo "test_api: every command, every bad request 4xx (hostile JSON, chunked oversize), idle sockets, two clients, quit and SIGINT"
