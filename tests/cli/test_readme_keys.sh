#!/usr/bin/env bash
# README's scene-key table is the one tools/scene_keys_table.sh prints from `impulse run --help`
# (the key table in engine/scene_keys.cpp): a key added, renamed or re-described there and not in
# README fails here, with the differing rows.
set -euo pipefail
bin="$1"; root="$2"
table=$(mktemp); trap 'rm -f "$table" "$table.readme"' EXIT
bash "$root/tools/scene_keys_table.sh" "$bin" > "$table"
start=$(grep -n -x -F "$(head -n 1 "$table")" "$root/README.md" | head -n 1 | cut -d: -f1)
[ -n "$start" ] || { echo "README.md has no scene-key table (no line '$(head -n 1 "$table")')"; exit 1; }
sed -n "${start},$((start + $(wc -l < "$table") - 1))p" "$root/README.md" > "$table.readme"
if ! diff -u --label README.md --label "tools/scene_keys_table.sh" "$table.readme" "$table"; then
    echo "README's scene-key table differs from the key table: run tools/scene_keys_table.sh and paste its output"
    exit 1
fi
# The row after the table is not another key row (a key left in README after it was removed).
after=$(sed -n "$((start + $(wc -l < "$table")))p" "$root/README.md")
case "$after" in '| `'*) echo "README's scene-key table has a row past the key table's end: $after"; exit 1 ;; esac
echo "README's scene-key table matches ($(($(wc -l < "$table") - 2)) keys)"
