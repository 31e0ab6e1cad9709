# Sourced by the live-server tests and the soak bench: a scratch folder ($work), a free loopback
# port ($port) and serve_start, which starts `impulse live --serve` there. When the script exits,
# the server ($server, its pid; "" once it is gone) is killed and $work removed.
#   serve_start IMPULSE [ARGS...]   non-zero when /api/stats does not answer within 10 s
# The port is one the kernel picks as free (bound to port 0, then released); if another process
# takes it before the server binds, the server exits and serve_start tries a new port, 3 times.
# Job control is on while the server starts: a non-interactive shell starts background jobs with
# SIGINT ignored, impulse keeps a signal ignored on entry ignored (as nohup expects), and the
# tests stop it with SIGINT.
work=$(mktemp -d /tmp/impulse-serve.XXXXXX)
free_port() {
    python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2>/dev/null ||
        echo $((20000 + RANDOM % 20000))
}
port=$(free_port)
server=""
serve_cleanup() {
    [ -n "$server" ] && kill "$server" 2>/dev/null || true
    rm -rf "$work"
}
trap serve_cleanup EXIT
serve_start() {
    local impulse=$1
    shift
    for _try in 1 2 3; do
        set -m
        "$impulse" live --serve "127.0.0.1:$port" --out "$work/live" -q "$@" &
        server=$!
        set +m
        for _ in $(seq 100); do
            curl -sf -o /dev/null "http://127.0.0.1:$port/api/stats" 2>/dev/null && return 0
            kill -0 "$server" 2>/dev/null || break  # it exited: the port was taken after all
            sleep 0.1
        done
        kill -0 "$server" 2>/dev/null && return 1  # running but not answering
        server=""
        port=$(free_port)
    done
    return 1
}
