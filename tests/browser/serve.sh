# Sourced by the live-server tests and the soak bench: a scratch folder ($work), a random loopback
# port ($port) and serve_start, which starts `impulse live --serve` there. When the script exits,
# the server ($server, its pid; "" once it is gone) is killed and $work removed.
#   serve_start IMPULSE [ARGS...]   non-zero when /api/stats does not answer within 10 s
# Job control is on while the server starts: a non-interactive shell starts background jobs with
# SIGINT ignored, impulse keeps a signal ignored on entry ignored (as nohup expects), and the
# tests stop it with SIGINT.
work=$(mktemp -d /tmp/impulse-serve.XXXXXX)
port=$((20000 + RANDOM % 20000))
server=""
serve_cleanup() {
    [ -n "$server" ] && kill "$server" 2>/dev/null || true
    rm -rf "$work"
}
trap serve_cleanup EXIT
serve_start() {
    local impulse=$1
    shift
    set -m
    "$impulse" live --serve "127.0.0.1:$port" --out "$work/live" -q "$@" &
    server=$!
    set +m
    for _ in $(seq 100); do
        curl -sf -o /dev/null "http://127.0.0.1:$port/api/stats" 2>/dev/null && return 0
        sleep 0.1
    done
    return 1
}
