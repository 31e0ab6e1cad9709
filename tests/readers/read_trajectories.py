"""Reads one run's trajectory.xyz with ASE and the same run's trajectory.pvd series with VTK,
and checks each reader's view against the file's own text and against the other reader.
Usage: read_trajectories.py XYZ_RUN_DIR VTP_RUN_DIR FRAMES DISKS PBC(T|F); exit 1 on a mismatch."""
import os
import sys
import xml.etree.ElementTree as ET

import ase.io
import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

xyz_dir, vtp_dir, frames, disks, pbc = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5] == "T"
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


# The file as text: per frame, the comment line's keys and the disk rows.
def text_frames(path):
    lines = open(path).read().splitlines()
    out, i = [], 0
    while i < len(lines):
        n = int(lines[i])
        head = lines[i + 1]
        rows = [l.split() for l in lines[i + 2:i + 2 + n]]
        out.append((head, rows))
        i += 2 + n
    return out


xyz = os.path.join(xyz_dir, "trajectory.xyz")
text = text_frames(xyz)
atoms = ase.io.read(xyz, index=":")  # the call that stopped with KeyError: 'D'
check(len(atoms) == frames == len(text), f"ASE frames {len(atoms)}, file frames {len(text)}, expected {frames}")
for k, (a, (head, rows)) in enumerate(zip(atoms, text)):
    names = "species pos velo momenta masses radius class last_impulse".split()
    cols = np.array([[float(v) for v in r[1:]] for r in rows])  # pos 3, velo 3, momenta 3, mass, radius, class, impulse
    check(len(a) == disks, f"frame {k}: {len(a)} atoms")
    check(set(a.get_chemical_symbols()) == {"X"}, f"frame {k}: species {set(a.get_chemical_symbols())}")
    check(np.array_equal(a.get_positions(), cols[:, 0:3]), f"frame {k}: positions differ from the file")
    check(np.allclose(a.get_velocities(), cols[:, 3:6], rtol=1e-12, atol=0), f"frame {k}: get_velocities() differs from velo")
    check(np.abs(a.get_velocities()).max() > 0, f"frame {k}: get_velocities() all zero")
    check(np.array_equal(a.get_masses(), np.ones(disks)), f"frame {k}: masses not 1")
    check(np.array_equal(a.arrays["radius"], cols[:, 10]), f"frame {k}: radius")
    check(np.array_equal(a.arrays["class"], cols[:, 11].astype(int)), f"frame {k}: class")
    check(np.array_equal(a.arrays["last_impulse"], cols[:, 12]), f"frame {k}: last_impulse")
    check(list(a.get_pbc()) == [pbc, pbc, False], f"frame {k}: pbc {a.get_pbc()}")
    lattice = [float(v) for v in head.split('Lattice="')[1].split('"')[0].split()]
    check(np.array_equal(a.get_cell().array.ravel(), np.array(lattice)), f"frame {k}: cell")
    time = float(head.split("Time=")[1].split()[0])
    check(a.info["Time"] == time, f"frame {k}: info Time {a.info.get('Time')} != {time}")
    check(k == 0 or a.info["Time"] > atoms[k - 1].info["Time"], f"frame {k}: time not increasing")

# The series: the .pvd's DataSets in order, each file read by VTK's own XML reader.
pvd = ET.parse(os.path.join(vtp_dir, "trajectory.pvd")).getroot()
sets = pvd.find("Collection").findall("DataSet")
check(pvd.get("type") == "Collection", "pvd type")
check(len(sets) == frames, f"pvd lists {len(sets)} files, expected {frames}")
for k, (d, a) in enumerate(zip(sets, atoms)):
    reader = vtkXMLPolyDataReader()
    path = os.path.join(vtp_dir, d.get("file"))
    check(reader.CanReadFile(path) == 1, f"{path}: VTK cannot read it")
    reader.SetFileName(path)
    reader.Update()
    poly = reader.GetOutput()
    check(poly.GetNumberOfPoints() == disks and poly.GetNumberOfVerts() == disks, f"{path}: points/verts")
    pd = poly.GetPointData()
    pts = vtk_to_numpy(poly.GetPoints().GetData())
    t = float(d.get("timestep"))
    check(t == a.info["Time"], f"{path}: pvd timestep {t} != xyz Time {a.info['Time']}")
    check(vtk_to_numpy(poly.GetFieldData().GetArray("TimeValue"))[0] == t, f"{path}: TimeValue")
    check(np.array_equal(pts, a.get_positions()), f"{path}: points differ from ASE's positions")
    check(np.array_equal(vtk_to_numpy(pd.GetArray("velocity")), a.get_velocities()), f"{path}: velocity")
    check(np.array_equal(vtk_to_numpy(pd.GetArray("radius")), a.arrays["radius"]), f"{path}: radius")
    check(np.array_equal(vtk_to_numpy(pd.GetArray("class")), a.arrays["class"]), f"{path}: class")
    # Float32 in the .vtp, double in ASE, both read from the same 6 digits.
    check(np.allclose(vtk_to_numpy(pd.GetArray("last_impulse")), a.arrays["last_impulse"], rtol=1e-6, atol=0),
          f"{path}: last_impulse")

for f in failures[:20]:
    print("read_trajectories:", f, file=sys.stderr)
print(f"read_trajectories: {xyz_dir}: {len(atoms)} ASE frames, {len(sets)} VTK files, {len(failures)} mismatches")
sys.exit(1 if failures else 0)
