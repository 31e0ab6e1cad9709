#!/usr/bin/python3
"""Lattice orientation of the dense pile in hopper runs, against each run's v_f and S_max.

Monodisperse disks crystallise in the pile. For every disk with at least 4 neighbours closer than
1.3 d, the bond-orientational order psi6 = mean over neighbours of exp(6 i theta_bond) gives how
hexagonal its surroundings are (|psi6|, 1 for a perfect lattice) and how the lattice is turned:
alpha = arg(psi6) / 6 in (-30, 30] degrees, 0 when a lattice row lies horizontal, +-30 when a row
stands vertical. A disk counts as ordered when |psi6| > 0.8. Per frame the script takes the
fraction of ordered disks whose lattice is closer to vertical rows than to horizontal ones
(|alpha| > 15 degrees), and per run the mean over its frames.

Usage: pile_orientation.py RUN_DIR...   (each with trajectory.xyz and summary.json, from e.g.
  impulse run --set output.trajectory='"xyz"' --set output.snapshot_every=100000 --out RUN_DIR)
Prints one line per run and, over three or more runs with ordered disks, the correlation of the fraction with v_f
and with S_max. Needs numpy (Debian: python3-numpy).
"""
import json
import sys

import numpy as np

NEIGHBOUR = 1.3   # d: first neighbour shell of a dense hexagonal packing
MIN_NEIGHBOURS = 4
ORDERED = 0.8     # |psi6| above which a disk's surroundings count as a lattice
VERTICAL = 15.0   # degrees: |alpha| above which the lattice is closer to vertical rows


def frames(path):
    """(event, positions) of every extended-XYZ frame of a trajectory.xyz."""
    with open(path) as f:
        while True:
            line = f.readline()
            if not line.strip():
                return
            n = int(line)
            header = f.readline()
            event = int(header.split("Event=")[1].split()[0])
            pos = np.array([f.readline().split()[1:3] for _ in range(n)], dtype=float)
            yield event, pos


def orientation(pos):
    """(fraction of dense disks that are ordered, fraction of ordered disks whose lattice stands
    closer to vertical rows); NaN where there are none."""
    dx = pos[None, :, 0] - pos[:, None, 0]
    dy = pos[None, :, 1] - pos[:, None, 1]
    dist = np.hypot(dx, dy)
    np.fill_diagonal(dist, np.inf)
    near = dist < NEIGHBOUR
    count = near.sum(axis=1)
    bond = np.where(near, np.exp(6j * np.arctan2(dy, dx)), 0).sum(axis=1)
    dense = count >= MIN_NEIGHBOURS
    psi6 = bond[dense] / count[dense]
    ordered = np.abs(psi6) > ORDERED
    if not ordered.any():
        return float(np.mean(ordered)) if dense.any() else float("nan"), float("nan")
    alpha = np.degrees(np.angle(psi6[ordered])) / 6
    return float(np.mean(ordered)), float(np.mean(np.abs(alpha) > VERTICAL))


def main(dirs):
    if not dirs:
        print(__doc__.strip().split("\n\n")[2], file=sys.stderr)
        return 2
    rows = []
    for d in dirs:
        try:
            per_frame = np.array([orientation(p) for _, p in frames(d + "/trajectory.xyz")])
            with open(d + "/summary.json") as f:
                s = json.load(f)
        except (OSError, ValueError, IndexError) as e:
            print(f"pile_orientation: {d}: {e}", file=sys.stderr)
            return 1
        ordered, vertical = np.nanmean(per_frame, axis=0)
        row = (vertical, s["flow_velocity"], s["s_max"])
        rows.append(row)
        print(f"{d}: ordered {ordered:.2f}, vertical-row fraction {vertical:.2f} over {len(per_frame)} frames, "
              f"v_f {row[1]:.4f}, S_max {row[2]:.2f}")
    r = np.array(rows)
    r = r[np.isfinite(r).all(axis=1)]  # runs without an ordered disk have no orientation
    if len(r) >= 3:
        print(f"correlation over {len(r)} runs: with v_f {np.corrcoef(r[:, 0], r[:, 1])[0, 1]:+.2f}, "
              f"with S_max {np.corrcoef(r[:, 0], r[:, 2])[0, 1]:+.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
