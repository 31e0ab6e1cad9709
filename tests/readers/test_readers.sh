#!/usr/bin/env bash
# The trajectories read by the readers they are for: ASE 3.22 (python3-ase: ase.io.read of
# trajectory.xyz, every frame) and VTK 9 (python3-vtk9: vtkXMLPolyDataReader on each .vtp of
# trajectory.pvd), checked against the files' own columns and against each other (the same run,
# written once in each format). Installs the two packages when they are missing (as root; CI
# runs as root); skips with 77, ctest's "skipped", when it cannot.
# Usage: tests/readers/test_readers.sh path/to/impulse
set -euo pipefail
impulse=$(readlink -f "$1")
here=$(cd "$(dirname "$0")" && pwd)
# Debian's python3-ase and python3-vtk9 are modules of Debian's own interpreter, not of whatever
# python3 comes first on PATH.
py=/usr/bin/python3
if ! "$py" -c 'import ase, vtkmodules, numpy' 2>/dev/null; then
    if [ "$(id -u)" -ne 0 ]; then echo "test_readers: skipped: python3-ase and python3-vtk9 missing, and installing needs root" >&2; exit 77; fi
    export DEBIAN_FRONTEND=noninteractive
    if ! { apt-get update -qq && apt-get install -y -qq --no-install-recommends python3-ase python3-vtk9 >/dev/null; }; then
        echo "test_readers: skipped: cannot install python3-ase python3-vtk9" >&2; exit 77
    fi
fi
work=$(mktemp -d /tmp/impulse-readers.XXXXXX)
trap 'rm -rf "$work"' EXIT
# 25 snapshots of 500 disks in the hopper (not periodic), 10 of 500 in the periodic box; each run twice
# with the same seed, once per format, so the two readers must see the same disks.
hopper="--events 30000 --set run.discard=5000 --set run.discard_replacements=0 --set output.snapshot_every=1000 --set output.movie=false -q"
box="--set scene.kind=box --set physics.gravity=0 --events 20000 --set run.discard=10000 --set output.snapshot_every=1000 --set output.movie=false -q"
"$impulse" run $hopper --trajectory xyz --out "$work/hopper-xyz"
"$impulse" run $hopper --trajectory vtp --out "$work/hopper-vtp"
"$impulse" run $box --trajectory xyz --out "$work/box-xyz"
"$impulse" run $box --trajectory vtp --out "$work/box-vtp"
"$py" "$here/read_trajectories.py" "$work/hopper-xyz" "$work/hopper-vtp" 25 500 F
"$py" "$here/read_trajectories.py" "$work/box-xyz" "$work/box-vtp" 10 500 T
echo "test_readers: ASE and VTK read both runs"
