#!/usr/bin/env bash
# The page of `impulse live --serve` driven by real input: headless Chromium (Debian's chromium)
# under playwright-core (npm, into CACHE; it downloads no browser) types, clicks and presses
# Enter in the page as a viewer would, and page_input.js checks each step against /api/stats.
# Installs chromium, nodejs and npm when missing (as root, or with sudo when it asks for no
# password; else skipped, 77). Usage: tests/browser/test_page.sh path/to/impulse CACHE
set -euo pipefail
impulse=$(readlink -f "$1")
cache=$2
here=$(cd "$(dirname "$0")" && pwd)
missing=()
command -v chromium >/dev/null || missing+=(chromium)
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
    sudo=()
    if [ "$(id -u)" -ne 0 ]; then
        if sudo -n true 2>/dev/null; then sudo=(sudo -n); else
            echo "test_page: skipped: ${missing[*]} missing and not root (nor sudo) to install them" >&2; exit 77
        fi
    fi
    export DEBIAN_FRONTEND=noninteractive
    "${sudo[@]}" apt-get update -qq && "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
# playwright-core 1.x drives the browser it is given (executablePath) over its DevTools pipe.
if [ ! -f "$cache/node_modules/playwright-core/package.json" ]; then
    mkdir -p "$cache"
    npm install --prefix "$cache" --no-audit --no-fund --no-save --loglevel=error playwright-core@1 >&2 ||
        { echo "test_page: npm could not install playwright-core into $cache" >&2; exit 1; }
fi
. "$here/serve.sh"
# A port free now (the kernel's pick), rather than serve.sh's random one, which a concurrent test
# may hold.
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
serve_start "$impulse" --set output.height=400 || { echo "test_page: the server did not come up" >&2; exit 1; }
NODE_PATH="$cache/node_modules" node "$here/page_input.js" "http://127.0.0.1:$port" "$work/live" "$work" "$impulse"
# The page's Stop ended the server; its exit status is that of a quit (0).
wait "$server" || { rc=$?; server=""; echo "test_page: after Stop the server exited with $rc" >&2; exit 1; }
server=""
