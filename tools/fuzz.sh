#!/usr/bin/env bash
# Fuzzes the scene reader and validation (tests/fuzz/fuzz_scene.cpp) and the checkpoint reader
# (tests/fuzz/fuzz_checkpoint.cpp) with libFuzzer for a bounded time: tools/fuzz.sh [SECONDS]
# (default 60, split evenly between the two). Installs clang and its runtime if missing, builds
# with clang in build-fuzz/, seeds the scene fuzzer from the shipped scenes and the malformed
# corpus, and the checkpoint fuzzer from real checkpoints of two small runs made now by
# $IMPULSE_BIN (default build/tools/impulse, built there if missing).
# Exits non-zero (and leaves the crashing input in build-fuzz/) if anything breaks.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
each=$(( (seconds + 1) / 2 ))
missing=()
for p in clang-14 libclang-rt-14-dev; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "fuzz: installing ${missing[*]}" >&2
    sudo=(); [ "$(id -u)" -eq 0 ] || sudo=(sudo)
    export DEBIAN_FRONTEND=noninteractive
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
tools/setup.sh >/dev/null  # the ordinary packages (CLI11, toml++, Eigen)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
      -DIMPULSE_FUZZ=ON >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target fuzz_scene fuzz_checkpoint >/dev/null

corpus=build-fuzz/corpus
mkdir -p "$corpus"
cp media/scenes/*.toml tests/corpus/bad-scenes/*.toml "$corpus"/

# Real checkpoints: two small runs (a box, a hopper; 1e6 collisions, so that the measurements
# reserve little), each killed as soon as its first checkpoint (after 1000 collisions) is
# written; the seed is the file without its 8-byte checksum, which the harness seals again.
bin="${IMPULSE_BIN:-build/tools/impulse}"
if [ ! -x "$bin" ]; then
    cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
    cmake --build build -j "$(nproc)" --target impulse >/dev/null
fi
ckpt_corpus=build-fuzz/corpus-checkpoint
rm -rf "$ckpt_corpus" build-fuzz/seed-runs
mkdir -p "$ckpt_corpus"
small="--events 1000000 --set run.discard=100 --set run.discard_replacements=0 --set analysis.window=10
       --set output.movie=false --set output.plots=false --checkpoint-every 1000 -q"
seed_run() {  # NAME, then scene settings
    local name="$1" dir="build-fuzz/seed-runs/$1"; shift
    # shellcheck disable=SC2086
    "$bin" run $small "$@" --out "$dir" 2>/dev/null &
    local pid=$! waited=0
    while [ ! -f "$dir/checkpoint.bin" ] && kill -0 "$pid" 2>/dev/null && [ $waited -lt 3000 ]; do
        sleep 0.01; waited=$((waited + 1))
    done
    kill -KILL "$pid" 2>/dev/null || true  # the checkpoint is complete once it has its name
    wait "$pid" || true
    [ -f "$dir/checkpoint.bin" ] || { echo "fuzz: no checkpoint from the $name seed run" >&2; exit 1; }
    head -c -8 "$dir/checkpoint.bin" > "$ckpt_corpus/$name.bin"
}
seed_run box --set scene.kind=box --set particles.count=64 --set physics.gravity=0 --set physics.restitution=1
seed_run hopper --set particles.count=40
max_len=$(( $(stat -c %s "$ckpt_corpus"/*.bin | sort -n | tail -1) + 4096 ))

cd build-fuzz
fuzz() {  # TARGET CORPUS MAX_LEN: a short tail when it passes, the whole report when it fails
    echo "fuzz: ${1#fuzz_} reader, ${each} s"
    if ! ./tests/fuzz/"$1" -max_total_time="$each" -max_len="$3" -timeout=10 "$2" > "$1.log" 2>&1; then
        grep -v '^INFO\|^#[0-9]' "$1.log" | tail -n 60
        return 1
    fi
    tail -n 1 "$1.log"
}
fuzz fuzz_scene corpus 4096
fuzz fuzz_checkpoint corpus-checkpoint "$max_len"
