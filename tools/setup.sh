#!/usr/bin/env bash
# Installs the Debian 12 packages impulse needs (only those missing), then configures and builds
# into build/ (Release). Safe to run again: it does only what is left to do.
#   tools/setup.sh            install + build
#   BUILD_DIR=dir tools/setup.sh   build elsewhere (BUILD_TYPE, CMAKE_ARGS likewise)
#   BUILD_TARGETS=impulse tools/setup.sh   build only these targets (tools/demo.sh: no tests)
set -euo pipefail
cd "$(dirname "$0")/.."

# Renderer: OSMesa (CPU OpenGL), libpng, FFmpeg libraries (H.264 via libx264), FreeType with
# the DejaVu font; ffmpeg for ffprobe, which the tests use as an independent reader of movies;
# cpp-httplib for the browser view and nlohmann-json for its API (a strict JSON parser), curl for
# its API test; toml++ reads scene files (TOML 1.0); libedit is the live prompt's line editor;
# numpy for tools/analysis/pile_orientation.py and its test.
packages=(cmake make g++ pkg-config libeigen3-dev libcli11-dev libtomlplusplus-dev catch2
          libosmesa6-dev libpng-dev libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
          libfreetype-dev fonts-dejavu-core ffmpeg libcpp-httplib-dev nlohmann-json3-dev curl
          libedit-dev python3 python3-numpy)

missing=()
for p in "${packages[@]}"; do
    if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$p")
    fi
done
if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}" >&2
    if [ "$(id -u)" -eq 0 ]; then
        sudo=()
    elif command -v sudo >/dev/null; then
        sudo=(sudo)
    else
        echo "setup: need root (or sudo) to install: ${missing[*]}" >&2
        exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    "${sudo[@]}" apt-get update -qq
    "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

build="${BUILD_DIR:-build}"
# CMAKE_ARGS: extra configure options, e.g. CMAKE_ARGS=-DIMPULSE_SANITIZE=ON (see .ci/run).
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE="${BUILD_TYPE:-Release}" ${CMAKE_ARGS:-} >/dev/null
# shellcheck disable=SC2086  # BUILD_TARGETS is a space-separated list of targets
cmake --build "$build" -j "$(nproc)" ${BUILD_TARGETS:+--target $BUILD_TARGETS}
