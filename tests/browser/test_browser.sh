#!/usr/bin/env bash
# Browser test of `impulse live --serve`: headless Chromium (Debian's chromium, installed here if
# missing) loads the page with ?set=hopper.opening:10, which changes the opening control through
# the page's own handler (as a click and typing would), and takes a screenshot. Checked: the API
# then reports the new opening, the screenshot is a PNG of the page, and a frame fetched after the
# change differs from one fetched before (the wider opening is drawn).
# Usage: tests/browser/test_browser.sh path/to/impulse
set -euo pipefail
impulse=$(readlink -f "$1")
if ! command -v chromium >/dev/null; then
    # 77 is ctest's "skipped" (SKIP_RETURN_CODE); CI runs as root and installs it.
    if [ "$(id -u)" -ne 0 ]; then echo "test_browser: skipped: chromium missing and not root to install it" >&2; exit 77; fi
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq && apt-get install -y -qq --no-install-recommends chromium >/dev/null
fi
. "$(dirname "$0")/serve.sh"
serve_start "$impulse" --set output.height=400 || { echo "test_browser: the server did not come up" >&2; exit 1; }
api() { local path=$1; shift; curl -sf "http://127.0.0.1:$port$path" "$@"; }
api /api/command -X POST -d '{"command":"pause"}' >/dev/null
api /frame.png > "$work/before.png"
grep -q '"opening": 9.0' <(api /api/stats) || { echo "test_browser: the opening did not start at 9" >&2; exit 1; }
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking \
         --disable-component-update --disable-sync --user-data-dir="$work/profile" --window-size=1280,900 \
         --virtual-time-budget=5000 --screenshot="$work/page.png" \
         "http://127.0.0.1:$port/?set=hopper.opening:10" >"$work/chromium.log" 2>&1 || true
stats=$(api /api/stats)
if ! grep -q '"opening": 10.0' <<<"$stats"; then
    echo "test_browser: after the page's change the API reports: ${stats:0:200}" >&2
    cat "$work/chromium.log" >&2
    exit 1
fi
[ "$(head -c 8 "$work/page.png" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ] ||
    { echo "test_browser: no screenshot" >&2; exit 1; }
api /frame.png > "$work/after.png"
# The frame with the wider opening differs from the one before (diff exits 1 when it differs).
if "$impulse" diff "$work/before.png" "$work/after.png" --max 0 >/dev/null; then
    echo "test_browser: the frame did not change with the opening" >&2
    exit 1
fi
api /api/command -X POST -d '{"command":"quit"}' >/dev/null
wait "$server"
server=""
echo "test_browser: the page changed the opening to 10 (the API and the frame agree)"
