#!/usr/bin/python3
"""tools/analysis/pile_orientation.py on constructed lattices with a known answer: a hexagonal
patch with horizontal rows gives vertical-row fraction 0, the same patch turned by 30 degrees 1,
a turn of 10 degrees (closer to horizontal) 0 and of 20 degrees 1; a gas (no disk with four close
neighbours ordered) gives nan; the correlations over runs come out with the signs built in."""
import json
import math
import os
import subprocess
import sys
import tempfile

SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "tools", "analysis", "pile_orientation.py")


def lattice(turn_degrees, n=12):
    a = math.radians(turn_degrees)
    pts = []
    for r in range(n):
        for c in range(n):
            x, y = c + 0.5 * (r % 2), r * math.sqrt(3) / 2
            pts.append((x * math.cos(a) - y * math.sin(a), x * math.sin(a) + y * math.cos(a)))
    return pts


def write_run(folder, pts, v_f, s_max, frames=2):
    os.makedirs(folder)
    with open(os.path.join(folder, "trajectory.xyz"), "w") as f:
        for k in range(frames):
            f.write(f"{len(pts)}\nTime={k} Event={1000 * k}\n")
            for x, y in pts:
                f.write(f"X {x} {y} 0 0 0 0\n")
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump({"flow_velocity": v_f, "s_max": s_max}, f)


def main():
    try:
        import numpy  # noqa: F401  (the script needs it; tools/setup.sh installs python3-numpy)
    except ImportError:
        print("numpy is not installed (Debian: python3-numpy): skipped")
        return 77
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        cases = [(0, 0.0), (30, 1.0), (10, 0.0), (20, 1.0)]
        dirs = []
        for k, (turn, _) in enumerate(cases):
            d = os.path.join(tmp, f"run{k}")
            # S_max falls and v_f rises with the vertical fraction, by construction.
            write_run(d, lattice(turn), 1.0 + 0.01 * cases[k][1], 20 - 5 * cases[k][1] + k * 0.1)
            dirs.append(d)
        gas = os.path.join(tmp, "gas")
        write_run(gas, [(3 * i, 0) for i in range(20)], 1.0, 10)
        out = subprocess.run([sys.executable, SCRIPT] + dirs + [gas], capture_output=True, text=True)
        if out.returncode != 0:
            print(out.stderr)
            return 1
        lines = out.stdout.splitlines()
        for k, (turn, want) in enumerate(cases):
            got = float(lines[k].split("vertical-row fraction ")[1].split()[0])
            ok = got == want
            failures += not ok
            print(f"turn {turn:2d} degrees: vertical-row fraction {got} (want {want}) {'ok' if ok else 'FAIL'}")
        gas_ok = "vertical-row fraction nan" in lines[len(cases)]
        failures += not gas_ok
        print(f"gas: {lines[len(cases)].split(': ', 1)[1]} {'ok' if gas_ok else 'FAIL'}")
        corr = lines[-1]
        signs_ok = "with v_f +" in corr and "with S_max -" in corr
        failures += not signs_ok
        print(f"{corr} {'ok' if signs_ok else 'FAIL'}")
        bad = subprocess.run([sys.executable, SCRIPT, os.path.join(tmp, "missing")], capture_output=True, text=True)
        bad_ok = bad.returncode == 1 and bad.stderr.startswith("pile_orientation: ")
        failures += not bad_ok
        print(f"missing run folder: exit {bad.returncode} {'ok' if bad_ok else 'FAIL'}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
