#!/usr/bin/env bash
# Every repository path that README and docs/ name exists: tests/docs/check_paths.sh ROOT FILE...
# A path is a word starting with one of the project's top-level folders (docs/, tools/, tests/,
# media/, engine/, render/, shaders/, cmake/, bench/, .ci/); a trailing ":LINE" and punctuation
# are dropped, and patterns (with * or {}) are skipped. Prints each missing path as FILE: PATH.
set -euo pipefail
root="$1"; shift
missing=0 seen=0
for f in "$@"; do
    while read -r p; do
        case "$p" in *'*'* | *'{'* | '') continue ;; esac
        seen=$((seen + 1))
        if [ ! -e "$root/$p" ]; then
            echo "${f#"$root"/}: $p does not exist"
            missing=$((missing + 1))
        fi
    done < <(grep -oE '(^|[^A-Za-z0-9_./-])(docs|tools|tests|media|engine|render|shaders|cmake|bench|\.ci)/[A-Za-z0-9_./*{}-]+' "$f" |
             sed -E 's/^[^a-z.]//; s/:[0-9].*$//; s/[.,:;)]+$//')
done
[ "$missing" -eq 0 ] || { echo "$missing of $seen named paths do not exist"; exit 1; }
echo "all $seen named paths exist"
