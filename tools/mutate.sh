#!/usr/bin/env bash
# Mutation check: each mutation below is a small deliberate bug (a formula constant, a comparison
# flipped, a threshold, a colour, a skipped call, a dropped temporary rename). Each is applied in
# turn to a scratch copy of the working tree, which is rebuilt (incrementally: the scratch copy
# and its build folder are kept between runs) and run against the part of the suite that should
# notice; the suite must fail. Prints one row per mutation, caught or survived, and exits 1 if
# any survived (or could not be applied: the line it edits has changed, so the list needs
# updating).
#
#   tools/mutate.sh              every mutation
#   tools/mutate.sh flow-x0.8    only those whose names match the pattern(s) (grep -E)
#   MUTATE_DIR=dir tools/mutate.sh   scratch copy elsewhere (default: $TMPDIR/impulse-mutate)
#   JOBS=n                       build jobs (default 2)
#
# The first run configures and builds the scratch copy from nothing (a full Release build); each
# mutation then recompiles the files that include the one it edits and relinks the test binaries
# it needs. Too long for CI: see README.md (Tests) for how long a run took.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
scratch="${MUTATE_DIR:-${TMPDIR:-/tmp}/impulse-mutate}"
src="$scratch/src"
build="$scratch/build"
jobs="${JOBS:-2}"

# Grouped by the file they edit, so that the rebuild after restoring a file is shared with the
# next mutation of the same file.
# name | file | text to find (literal, must occur; every occurrence is replaced) | replacement | build targets | ctest label | ctest -R regex
mutations=(
"impulse-1pct|engine/collide.h|const double q = 0.5 * (1.0 + e) * gn;|const double q = 0.505 * (1.0 + e) * gn;|engine_tests|engine|collision|gas|measure"
"wall-tangential|engine/collide.h|+ (beta * vt) * t;|+ (0.99 * beta * vt) * t;|engine_tests|engine|collision|bouncing ball|hopper"
"overlap-threshold|engine/engine_loop.h|if (overlap > 1e-6 * e_.p_.sigma) {|if (overlap > 1e-1 * e_.p_.sigma) {|impulse cli_tests|cli|watchdogs"
"nonfinite-unchecked|engine/engine_loop.h|if (!std::isfinite(impulse)) non_finite(|if (false) non_finite(|impulse cli_tests|cli|watchdogs"
"tc-pair-j-ignored|engine/collide.h|now - last_j < tc;|now - last_j < -1.0;|engine_tests|engine|TC"
"tc-pair-i-ignored|engine/collide.h|return now - last_i < tc |return now - last_i < -1.0 |engine_tests|engine|TC"
"cutoff-pair-never|engine/engine_loop.h|if (-gn < e_.p_.v_cutoff) {|if (-gn < 0) {|engine_tests|engine|TC|cutoff"
"rebase-tlast-kept|engine/engine_loop.h|for (auto& t : e_.t_last_) t -= dt;|(void)0;|engine_tests|engine|TC|cutoff"
"sieve-p-1.1|engine/engine_loop.h|(p > 0 && e_.rng_.uniform() < p)|(p > 0 && e_.rng_.uniform() < 1.1 * p)|engine_tests|engine|sieve"
"injection-left-half|engine/engine_loop.h|const Vec2 r(geo.inject_x_lo + span * e_.rng_.uniform(), geo.inject_y);|const Vec2 r(geo.inject_x_lo + 0.5 * span * e_.rng_.uniform(), geo.inject_y);|engine_tests|engine|re-injected"
"checkpoint-waiting-refused|engine/engine.cpp|if (d.cell == -1 && !geometry_.periodic && pending_[i].kind == EventKind::Inject) continue;|(void)0;|engine_tests|engine|checkpoint"
"window-flush-late|engine/engine_loop.h|if (static_cast<std::int64_t>(e.records_used_) >= e.p_.window) {|if (static_cast<std::int64_t>(e.records_used_) > e.p_.window) {|engine_tests|engine|windows"
"jackknife-last-block|engine/observe/blocking.cpp|const double rc = c - (pc[hi] - pc[lo]), rm = m - (pm[hi] - pm[lo]);|const double rc = c - (pc[lo + length] - pc[lo]), rm = m - (pm[lo + length] - pm[lo]);|engine_tests|engine|blocking"
"jackknife-replica-row|engine/observe/blocking.cpp|const double rc = c - (pc[hi] - pc[lo]), rm = m - (pm[hi] - pm[lo]);|const double rc = c - (pc[hi] - pc[lo + 1]), rm = m - (pm[hi] - pm[lo + 1]);|engine_tests|engine|blocking"
"flow-x0.8|engine/observe/flow.cpp|sum -= e.velocity(i).y();|sum -= 0.8 * e.velocity(i).y();|engine_tests|engine|flow"
"flow-unweighted|engine/observe/flow.cpp|series_.add(dt * (sum / n), dt);|series_.add(sum / n, 1.0);|engine_tests|engine|flow"
"flow-band-edge|engine/observe/flow.cpp|if (y >= y_lo_ && y < y_hi_) {|if (y > y_lo_ && y < y_hi_) {|engine_tests|engine|flow"
"discharge-skipped|engine/observe/flow.cpp|if (rec.kind == CollisionKind::SieveExit) ++exits_;|if (rec.kind == CollisionKind::SieveExit) (void)exits_;|engine_tests|engine|flow"
"frequent-ge|engine/observe/frequent.cpp|f[i] = counts[i] / dt > omega0;|f[i] = counts[i] / dt >= omega0;|engine_tests|engine|frequent"
"cluster-size-series|engine/observe/frequent.cpp|return q / ((1 - q) * z);|return q / ((1 - q) * z) * (1 + 1e-9);|engine_tests|engine|S_max"
"ratio-bias-5pct|engine/observe/histogram.cpp|r.value = r.p_peak / r.p_min;|r.value = 1.05 * r.p_peak / r.p_min;|engine_tests|engine|ratio"
"ratio-imin-bin|engine/observe/histogram.cpp|lo_(i_min * 2.0 / 3.0), hi_(i_min * 4.0 / 3.0),|lo_(i_min * 0.7), hi_(i_min * 4.0 / 3.0),|engine_tests|engine|ratio"
"streamed-imin-lo|engine/observe/measurements.cpp|const double lo = i_min * 2.0 / 3.0, hi = i_min * 4.0 / 3.0;|const double lo = i_min * 0.7, hi = i_min * 4.0 / 3.0;|engine_tests|engine|ratio"
"streamed-imin-hi|engine/observe/measurements.cpp|const double lo = i_min * 2.0 / 3.0, hi = i_min * 4.0 / 3.0;|const double lo = i_min * 2.0 / 3.0, hi = i_min * 1.3;|engine_tests|engine|ratio"
"blocks-imin-lo|engine/observe/measurements.cpp|ratio_lo_(c.i_min * 2.0 / 3.0)|ratio_lo_(c.i_min * 0.7)|engine_tests|engine|ratio"
"blocks-imin-hi|engine/observe/measurements.cpp|ratio_hi_(c.i_min * 4.0 / 3.0)|ratio_hi_(c.i_min * 1.3)|engine_tests|engine|ratio"
"mean-impulse-5pct|engine/observe/measurements.cpp|r.mean_impulse = sum_impulse_ / n_all;|r.mean_impulse = 1.05 * sum_impulse_ / n_all;|impulse cli_tests|cli|measurement files"
"ratio-streamed-5pct|engine/observe/measurements.cpp|r.value = r.p_peak / r.p_min;|r.value = 1.05 * r.p_peak / r.p_min;|impulse cli_tests|cli|measurement files"
"frequent-factor-40|engine/observe/measurements.h|double frequent_factor = 50;|double frequent_factor = 40;|engine_tests|engine|frequent"
"frequent-red-215|render/disk_renderer.h|kFrequent{214, 39, 40, 255}|kFrequent{215, 39, 40, 255}|render_tests|render|golden"
"atomic-no-temporary|tools/run/output.cpp|tmp += \".tmp\";|;|output_tests|cli|atomic"
"summary-smax-5pct|tools/run/stage_measure.cpp|.add(\"s_max\", m.s_max)|.add(\"s_max\", 1.05 * m.s_max)|impulse cli_tests|cli|measurement files"
"paper-collapse-flipped|tools/paper/cmd_paper.cpp|d.tail < d.small ? \"**Yes**\"|d.tail > d.small ? \"**Yes**\"|impulse cli_tests|cli|paper --quick writes"
"energy-watchdog-off|tools/run/simulate.cpp|check_energy();|(void)0;|impulse cli_tests|cli|watchdogs"
"flow-observer-unlisted|tools/run/run_state.cpp|o.list.push_back(o.flow.get());|(void)0;|impulse cli_tests|cli|watchdogs"
)

if [ $# -gt 0 ]; then
    pattern="$(IFS='|'; echo "$*")"
    selected=()
    for m in "${mutations[@]}"; do
        [[ "${m%%|*}" =~ ^($pattern)$ ]] && selected+=("$m")
    done
    mutations=("${selected[@]}")
    [ ${#mutations[@]} -gt 0 ] || { echo "mutate: no mutation matches $*" >&2; exit 2; }
fi

# The scratch copy: the working tree's files (tracked and untracked, not ignored), copied only
# where they differ, with a fresh time stamp, so make rebuilds exactly what changed.
sync_tree() {
    mkdir -p "$src"
    (cd "$root" && git ls-files -co --exclude-standard -z) |
        while IFS= read -r -d '' f; do
            [ -f "$root/$f" ] || continue
            if ! cmp -s "$root/$f" "$src/$f"; then
                mkdir -p "$(dirname "$src/$f")"
                cp "$root/$f" "$src/$f"
            fi
        done
}

# Replaces every occurrence of the literal text (as sed s/old/new/g would); fails when it is not
# there.
apply() {
    python3 - "$1" "$2" "$3" <<'EOF'
import sys
path, old, new = sys.argv[1:]
text = open(path).read()
if old not in text:
    sys.exit(1)
open(path, "w").write(text.replace(old, new))
EOF
}

# The file as the scratch copy had it before the mutation (not the working tree's, which may have
# been edited since the run began), with a fresh time stamp: the next build recompiles it.
restore() {
    cp "$scratch/unmutated" "$src/$1"
    touch "$src/$1"
}

start=$(date +%s)
sync_tree
if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release >"$scratch/configure.log" 2>&1 ||
        { echo "mutate: configure failed, see $scratch/configure.log" >&2; exit 2; }
fi

# Every targeted test passes unmutated: otherwise a "caught" would mean nothing.
targets=$(for m in "${mutations[@]}"; do IFS='|' read -r _ _ _ _ t _ _ <<<"$m"; echo "$t"; done | sort -u)
echo "mutate: building the scratch copy in $build ($(echo $targets))" >&2
# shellcheck disable=SC2086
cmake --build "$build" -j"$jobs" --target $targets >"$scratch/build.log" 2>&1 ||
    { echo "mutate: the unmutated scratch copy does not build, see $scratch/build.log" >&2; exit 2; }
for m in "${mutations[@]}"; do
    IFS='|' read -r name _ _ _ _ label regex <<<"$m"
    if ! ctest --test-dir "$build" -L "$label" -R "$regex" -j"$jobs" >"$scratch/baseline-$name.log" 2>&1; then
        echo "mutate: $name's tests fail without the mutation, see $scratch/baseline-$name.log" >&2
        exit 2
    fi
done

survived=0
printf '%-22s %-34s %-10s %s\n' mutation file result seconds
for m in "${mutations[@]}"; do
    IFS='|' read -r name file old new target label regex <<<"$m"
    t0=$(date +%s)
    cp "$src/$file" "$scratch/unmutated"
    if ! apply "$src/$file" "$old" "$new"; then
        result="NOT-APPLIED"
        survived=$((survived + 1))
    elif ! cmake --build "$build" -j"$jobs" --target $target >"$scratch/build-$name.log" 2>&1; then
        result="NO-BUILD"  # a mutation must compile, or it tests the compiler
        survived=$((survived + 1))
    elif ctest --test-dir "$build" -L "$label" -R "$regex" -j"$jobs" >"$scratch/test-$name.log" 2>&1; then
        result="SURVIVED"
        survived=$((survived + 1))
    else
        result="caught"
    fi
    restore "$file"
    printf '%-22s %-34s %-10s %s\n' "$name" "$file" "$result" "$(($(date +%s) - t0))"
done
# Leave the scratch build matching the tree, so the next run starts from it.
cmake --build "$build" -j"$jobs" --target $targets >"$scratch/build.log" 2>&1 || true
echo "mutate: ${#mutations[@]} mutations, $survived survived or not applied, $(($(date +%s) - start)) s" >&2
[ "$survived" -eq 0 ]
