#!/usr/bin/env bash
# Fuzzes the scene reader and validation (tests/fuzz/fuzz_scene.cpp) with libFuzzer for a
# bounded time: tools/fuzz.sh [SECONDS] (default 60). Installs clang and its runtime if missing,
# builds with clang in build-fuzz/, seeds from the shipped scenes and the malformed corpus.
# Exits non-zero (and leaves the crashing input in build-fuzz/) if anything breaks.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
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
tools/setup.sh >/dev/null  # the ordinary packages (CLI11, Eigen)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 \
      -DIMPULSE_FUZZ=ON >/dev/null
cmake --build build-fuzz -j "$(nproc)" --target fuzz_scene >/dev/null
corpus=build-fuzz/corpus
mkdir -p "$corpus"
cp media/scenes/*.toml tests/corpus/bad-scenes/*.toml "$corpus"/
cd build-fuzz
./tests/fuzz/fuzz_scene -max_total_time="$seconds" -max_len=4096 -timeout=10 corpus 2>&1 | tail -n 5
