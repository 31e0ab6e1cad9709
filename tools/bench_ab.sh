#!/usr/bin/env bash
# A/B of two impulse binaries (say, main against a branch): the engine's collisions per second
# (events_per_second in summary.json, the event loop's own time) on the same hopper run, with the
# impulse observers on and with no observers, in interleaved rounds so that drift of the
# machine's speed hits both alike. Prints each round, then the medians and the median ratio.
#   tools/bench_ab.sh OLD_BINARY NEW_BINARY [ROUNDS]
set -euo pipefail
old=$1
new=$2
rounds=${3:-5}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
common=(--set hopper.opening=9 --set physics.tc=1e-6 --set run.discard=150000 --events 3000000
        --set output.movie=false --set output.plots=false -q)
plain=(--set analysis.impulses=false --set analysis.clusters=false --set analysis.flow=false)
# A binary that discards until the disks are replaced must discard by the count alone here, so
# both do the same work.
extra_for() { if "$1" run --help | grep -q discard_replacements; then echo --set run.discard_replacements=0; fi; }
read -r -a old_extra <<<"$(extra_for "$old")"
read -r -a new_extra <<<"$(extra_for "$new")"
rate() { grep -o '"events_per_second": [0-9.e+]*' "$1/summary.json" | cut -d' ' -f2; }
echo "case round old new new/old"
for r in $(seq "$rounds"); do
    for case in observers plain; do
        args=("${common[@]}")
        [ "$case" = plain ] && args+=("${plain[@]}")
        rm -rf "$work/old" "$work/new"  # each round a fresh folder: a run refuses one that holds a run
        "$old" run "${args[@]}" "${old_extra[@]}" --out "$work/old" >/dev/null 2>>"$work/stderr"
        "$new" run "${args[@]}" "${new_extra[@]}" --out "$work/new" >/dev/null 2>>"$work/stderr"
        a=$(rate "$work/old")
        b=$(rate "$work/new")
        echo "$case $r $a $b $(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.3f", b / a }')"
    done
done | tee "$work/rounds"
for case in observers plain; do
    awk -v c="$case" '$1 == c { print $5 }' "$work/rounds" | sort -g |
        awk -v c="$case" '{ v[NR] = $1 } END { m = NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2;
                           printf "%s: median new/old %.3f over %d rounds\n", c, m, NR }'
done
