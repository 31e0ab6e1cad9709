#!/usr/bin/env bash
# Prints README's scene-key table (markdown) from `impulse run --help`, the one source of truth:
#   tools/scene_keys_table.sh [path/to/impulse]
set -euo pipefail
bin="${1:-build/tools/impulse}"
echo '| key | default | unit | meaning |'
echo '|---|---|---|---|'
"$bin" run --help | awk '
    /^Scene keys/ { on = 1; next }
    on && /^  [a-z]+\.[a-z_]+ / {
        key = $1; def = $2
        rest = substr($0, index($0, "[")); unit = substr(rest, 2, index(rest, "]") - 2)
        text = substr(rest, index(rest, "]") + 2)
        gsub(/\|/, "\\|", text)
        printf "| `%s` | `%s` | %s | %s |\n", key, def, unit, text
    }'
