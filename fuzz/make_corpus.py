#!/usr/bin/env python3
"""Writes the seed corpora of the fuzz targets (docs/fuzzing.md) into fuzz/corpus/:

  fuzz_lammps_data/  small LAMMPS data files (atom_style sphere): plain, with velocities and
                     comments, an offset box, one atom
  fuzz_snapshot/     small snapshots: as granmix writes them now (format version 2, H5MD, from
                     `granmix import-lammps` of the data files above), in the old form
                     (version 1, variable-length strings, as granmix wrote before and h5py
                     writes by default), and with chunked + deflate storage and float32 / int64
                     types in both layouts (h5md_chunked_gzip.h5 as another H5MD writer might
                     store it). v1_granmix_*.h5 are what granmix's version-1 writer wrote for the
                     same data files: kept, not regenerated (this script cannot write them)

Usage: fuzz/make_corpus.py GRANMIX_EXE   (needs python3-h5py and numpy)
The output is deterministic apart from HDF5's own bytes; rerun after a format change.
"""
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
LMP = os.path.join(HERE, "corpus", "fuzz_lammps_data")
SNAP = os.path.join(HERE, "corpus", "fuzz_snapshot")

DATA = {
    "plain.data": """granmix test packing

3 atoms
2 atom types

0 0.01 xlo xhi
0 0.01 ylo yhi
0 0.01 zlo zhi

Atoms # sphere

1 1 0.002 2500 0.001 0.001 0.001
2 1 0.002 2500 0.005 0.005 0.005
3 2 0.001 2500 0.008 0.002 0.009
""",
    "velocities.data": """LAMMPS data file via write_data, version 2Aug2023, timestep = 1000, units = si

4 atoms
2 atom types

-0.005 0.005 xlo xhi
-0.005 0.005 ylo yhi
-0.005 0.005 zlo zhi

Masses

1 1
2 1

Atoms # sphere

1 1 0.002 2500 -0.004 0.001 0.001 0 0 0
2 1 0.002 2500 0.001 -0.003 0.002 0 0 1
3 2 0.001 2500 0.004 0.004 -0.004 -1 0 0
4 2 0.001 2500 0.0 0.0 0.0 0 0 0

Velocities

1 0.1 0 0 0 0 0
2 0 0.2 0 0 0 0
3 0 0 -0.3 0 0 0
4 0.01 0.02 0.03 0 0 0
""",
    "one_atom.data": """one # comment
1 atoms
1 atom types
0 1 xlo xhi
0 2 ylo yhi
0 3 zlo zhi
Atoms # sphere
7 1 0.5 1000 0.5 1.5 2.5
""",
}


def old_style(path, chunked=False):
    """A snapshot with variable-length string attributes (h5py's default for str)."""
    with h5py.File(path, "w", libver="earliest") as f:
        f.attrs["format"] = "granmix-snapshot"
        f.attrs["version"] = np.int64(1)
        f.create_group("box").attrs["lengths"] = np.array([1e-2, 1e-2, 1e-2])
        p = f.create_group("particles")
        kw = dict(chunks=True, compression="gzip", shuffle=True) if chunked else {}
        pos = np.array([[1e-3, 1e-3, 1e-3], [5e-3, 5e-3, 5e-3], [8e-3, 2e-3, 9e-3]])
        p.create_dataset("position", data=pos.astype(np.float32) if chunked else pos, **kw)
        p.create_dataset("radius", data=np.array([1e-3, 1e-3, 5e-4]), **kw)
        p.create_dataset("species", data=np.array([0, 0, 1], dtype=np.int64 if chunked else np.int32), **kw)
        if chunked:
            p.create_dataset("velocity", data=np.zeros((3, 3)), **kw)
        m = f.create_group("material")
        for k, v in dict(density=2500.0, stiffness=5e8, viscosity=0.0, background_viscosity=0.0).items():
            m.attrs[k] = v
        s = f.create_group("state")
        s.attrs["time"] = 0.5
        s.attrs["step"] = np.int64(12)
        s.attrs["stage"] = "relaxed"


def h5md_style(path):
    """A version-2 (H5MD) snapshot as h5py writes it: chunked + deflate, float32 / int64,
    variable-length strings."""
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "granmix-snapshot"
        f.attrs["version"] = np.int64(2)
        h = f.create_group("h5md")
        h.attrs["version"] = np.array([1, 1], dtype=np.int32)
        h.create_group("author").attrs["name"] = "someone"
        c = h.create_group("creator")
        c.attrs["name"] = "h5py"
        c.attrs["version"] = h5py.__version__
        g = f.create_group("particles/trajectory")
        kw = dict(chunks=True, compression="gzip", shuffle=True)
        b = g.create_group("box")
        b.attrs["dimension"] = 3
        b.attrs["boundary"] = ["periodic"] * 3
        e = b.create_group("edges")
        e.create_dataset("value", data=np.diag([1e-2, 1.1e-2, 1.2e-2])[None].astype(np.float32), **kw)
        p = g.create_group("position")
        pos = np.array([[[1e-3, 1e-3, 1e-3], [5e-3, 5e-3, 5e-3], [8e-3, 2e-3, 9e-3]]])
        p.create_dataset("value", data=pos.astype(np.float32), **kw).attrs["unit"] = "m"
        p.create_dataset("step", data=np.array([12], dtype=np.int64), **kw)
        p.create_dataset("time", data=np.array([0.5]), **kw).attrs["unit"] = "s"
        e["step"] = p["step"]
        e["time"] = p["time"]
        v = g.create_group("velocity")
        v.create_dataset("value", data=np.zeros((1, 3, 3)), **kw)
        v["step"] = p["step"]
        v["time"] = p["time"]
        g.create_dataset("radius", data=np.array([1e-3, 1e-3, 5e-4]), **kw).attrs["unit"] = "m"
        g.create_dataset("species", data=np.array([0, 0, 1], dtype=np.int64), **kw)
        g.create_dataset("id", data=np.arange(3, dtype=np.int64), **kw)
        m = f.create_group("granmix/material")
        for k, val in dict(density=2500.0, stiffness=5e8, viscosity=0.0, background_viscosity=0.0).items():
            m.attrs[k] = val
        m.attrs["law"] = "linear"
        f.create_group("granmix/state").attrs["stage"] = "relaxed"


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    exe = sys.argv[1]
    os.makedirs(LMP, exist_ok=True)
    os.makedirs(SNAP, exist_ok=True)
    for name, text in DATA.items():
        with open(os.path.join(LMP, name), "w") as f:
            f.write(text)
        out = os.path.join(SNAP, "granmix_" + name.replace(".data", ".h5"))
        subprocess.run([exe, "import-lammps", os.path.join(LMP, name), "--out", out, "--law", "linear",
                        "--stiffness", "5e8", "--viscosity", "1", "--background-viscosity", "0.1"], check=True,
                       stdout=subprocess.DEVNULL)
        # and the LAMMPS file granmix writes back (export-lammps)
        subprocess.run([exe, "export-lammps", out, "--out", os.path.join(LMP, "export_" + name)], check=True,
                       stdout=subprocess.DEVNULL)
    old_style(os.path.join(SNAP, "old_vlen_strings.h5"))
    old_style(os.path.join(SNAP, "old_chunked_gzip.h5"), chunked=True)
    h5md_style(os.path.join(SNAP, "h5md_chunked_gzip.h5"))


if __name__ == "__main__":
    main()
