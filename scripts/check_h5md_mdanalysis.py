#!/usr/bin/env python3
"""granmix's HDF5 files read by MDAnalysis' H5MD reader (docs/format.md): a snapshot written by
`granmix import-lammps` and the trajectory of a small `granmix run` with
output.trajectory_every. Checks the number of atoms, the positions, velocities, box, time and
step against the values granmix was given, and the H5MD 1.1 metadata with h5py.

Usage: scripts/check_h5md_mdanalysis.py GRANMIX_EXE   (Debian python3-mdanalysis, h5py, numpy)
Exit 0 when every check passes; 1 with the failed check otherwise.
"""
import os
import subprocess
import sys
import tempfile
import warnings

import h5py
import numpy as np

warnings.filterwarnings("ignore", category=DeprecationWarning)
import MDAnalysis as mda  # noqa: E402
import MDAnalysis.units  # noqa: E402
from MDAnalysis.coordinates.H5MD import H5MDReader  # noqa: E402


def register_metre():
    """MDAnalysis (2.4) knows the length units A, nm, pm and fm but not the SI metre that
    granmix's files declare (H5MD unit "m"), and its H5MD reader refuses an unknown unit even
    with convert_units=False. Three table entries teach it the metre (1 A = 1e-10 m)."""
    MDAnalysis.units.lengthUnit_factor.setdefault("m", 1e-10)
    MDAnalysis.units.unit_types.setdefault("m", "length")
    H5MDReader._unit_translation["length"].setdefault("m", "m")

DATA = """LAMMPS data file

4 atoms
2 atom types

-0.005 0.005 xlo xhi
-0.005 0.006 ylo yhi
-0.005 0.007 zlo zhi

Atoms # sphere

1 1 0.002 2500 -0.004 0.001 0.001
2 1 0.002 2500 0.001 -0.003 0.002
3 2 0.001 2500 0.004 0.004 -0.004
4 2 0.001 2500 0.0 0.0 0.0

Velocities

1 0.1 0 0 0 0 0
2 0 0.2 0 0 0 0
3 0 0 -0.3 0 0 0
4 0.01 0.02 0.03 0 0 0
"""
# what granmix stores: the box moved to the origin, positions wrapped into [0, L)
LENGTHS = np.array([0.010, 0.011, 0.012])
POSITIONS = np.array([[0.001, 0.006, 0.006], [0.006, 0.002, 0.007], [0.009, 0.009, 0.001], [0.005, 0.005, 0.005]])
VELOCITIES = np.array([[0.1, 0, 0], [0, 0.2, 0], [0, 0, -0.3], [0.01, 0.02, 0.03]])
RADII = np.array([0.001, 0.001, 0.0005, 0.0005])

failures = []
passes = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    (passes if cond else failures).append(what)


def text(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def check_h5md_metadata(path, n):
    with h5py.File(path, "r") as f:
        check(list(f["h5md"].attrs["version"]) == [1, 1], "h5md version [1, 1]")
        check(text(f["h5md/creator"].attrs["name"]) == "granmix", "h5md creator granmix")
        check(len(text(f["h5md/creator"].attrs["version"])) > 0, "h5md creator version")
        check("name" in f["h5md/author"].attrs, "h5md author name")
        check(text(f["h5md/modules/units"].attrs["system"]) == "SI", "units module, SI")
        g = f["particles/trajectory"]
        check(int(g["box"].attrs["dimension"]) == 3, "box dimension 3")
        check([text(b) for b in g["box"].attrs["boundary"]] == ["periodic"] * 3, "box periodic")
        check(text(g["position/value"].attrs["unit"]) == "m", "position unit m")
        check(text(g["position/time"].attrs["unit"]) == "s", "time unit s")
        check(text(g["velocity/value"].attrs["unit"]) == "m s-1", "velocity unit m s-1")
        check(text(g["radius"].attrs["unit"]) == "m", "radius unit m")
        check(g["position/step"].dtype.kind == "i" and g["species"].dtype.kind == "i" and g["id"].dtype.kind == "i",
              "step, species and id stored as integers")
        check(list(g["id"][...]) == list(range(n)), "id 0 ... N-1")
        check(g["position/step"].id == g["box/edges/step"].id == g["velocity/step"].id, "one step dataset, hard-linked")
        check("material" in f["granmix"] and "granmix" in f["h5md/modules"], "granmix module group")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    exe = sys.argv[1]
    with tempfile.TemporaryDirectory() as tmp:
        # ---- a snapshot: one frame ----
        data = os.path.join(tmp, "four.data")
        with open(data, "w") as fh:
            fh.write(DATA)
        snap = os.path.join(tmp, "four.h5")
        subprocess.run([exe, "import-lammps", data, "--out", snap, "--law", "linear", "--stiffness", "5e8", "--viscosity", "1",
                        "--background-viscosity", "0.1"], check=True)
        check_h5md_metadata(snap, 4)
        # as MDAnalysis 2.4 is, it refuses the file for its unit "m" alone
        try:
            H5MDReader(snap, convert_units=False)
            check(False, "MDAnalysis without the metre refuses the unit m (if it reads it now, drop register_metre)")
        except RuntimeError as e:
            check("'m' is not recognized" in str(e), "MDAnalysis without the metre refuses the unit m: %s" % e)
        register_metre()
        # Its reader counts the atoms itself (position/value); a Universe needs a topology, here
        # the minimal one of that many atoms (refused if the reader's count differs).
        check(H5MDReader(snap, convert_units=False).n_atoms == 4, "snapshot: MDAnalysis' reader counts 4 atoms")
        u = mda.Universe(snap, format="H5MD", topology_format="MINIMAL", n_atoms=4, convert_units=False)
        check(len(u.atoms) == 4, "snapshot: MDAnalysis sees 4 atoms")
        check(u.trajectory.n_frames == 1, "snapshot: one frame")
        ts = u.trajectory[0]
        check(np.allclose(ts.positions, POSITIONS, rtol=0, atol=1e-9), "snapshot: positions")
        check(np.allclose(ts.velocities, VELOCITIES, rtol=1e-6, atol=1e-9), "snapshot: velocities")
        check(np.allclose(ts.dimensions, list(LENGTHS) + [90, 90, 90], rtol=1e-6), "snapshot: box %s" % ts.dimensions)
        with h5py.File(snap, "r") as f:
            check(np.allclose(f["particles/trajectory/radius"][...], RADII, rtol=1e-12), "snapshot: radii")
        u.trajectory.close()
        # with unit conversion: MDAnalysis' own units, angstrom and angstrom/ps
        u = mda.Universe(snap, format="H5MD", topology_format="MINIMAL", n_atoms=4)
        ts = u.trajectory[0]
        check(np.allclose(ts.positions, POSITIONS * 1e10, rtol=1e-6), "snapshot: positions in angstrom")
        check(np.allclose(ts.dimensions[:3], LENGTHS * 1e10, rtol=1e-6), "snapshot: box in angstrom")
        check(np.allclose(ts.velocities, VELOCITIES * 1e10 * 1e-12, rtol=1e-6, atol=1e-9), "snapshot: velocities in A/ps")
        u.trajectory.close()

        # ---- a trajectory: the loading and unloading of a small run ----
        cfg = os.path.join(tmp, "run.toml")
        with open(cfg, "w") as fh:
            fh.write("[mixture]\nn_a = 120\nn_b = 6\n[protocol]\nnu_states = [0.80]\nremove_fines_state = false\n"
                     "[output]\ntrajectory_every = 500\n")
        run = os.path.join(tmp, "run")
        subprocess.run([exe, "run", cfg, "--out", run], check=True, stdout=subprocess.DEVNULL)
        traj = os.path.join(run, "trajectory.h5")
        check(os.path.exists(os.path.join(run, "trajectory.xdmf")), "trajectory.xdmf beside trajectory.h5")
        check_h5md_metadata(traj, 126)
        check(H5MDReader(traj, convert_units=False).n_atoms == 126, "trajectory: MDAnalysis' reader counts 126 atoms")
        u = mda.Universe(traj, format="H5MD", topology_format="MINIMAL", n_atoms=126, convert_units=False)
        nf = u.trajectory.n_frames
        check(len(u.atoms) == 126, "trajectory: 126 atoms")
        check(nf >= 5, "trajectory: %d frames" % nf)
        times, steps, edges = [], [], []
        for ts in u.trajectory:
            times.append(ts.time)
            steps.append(ts.data["step"])
            edges.append(ts.dimensions[0])
            inside = np.all((ts.positions >= -1e-6 * ts.dimensions[0]) & (ts.positions <= ts.dimensions[:3] * (1 + 1e-6)))
            if not inside:
                check(False, "trajectory: frame %d positions inside the box" % ts.frame)
        check(all(np.diff(times) > 0) and all(np.diff(steps) > 0), "trajectory: time and step increase")
        k = int(np.argmin(edges))
        check(0 < k < nf - 1 and edges[0] > edges[k] < edges[-1], "trajectory: the box shrinks (loading) then grows "
              "(unloading): edges %.4g -> %.4g -> %.4g m" % (edges[0], edges[k], edges[-1]))
        with h5py.File(traj, "r") as f:
            g = f["particles/trajectory"]
            check(np.allclose(g["box/edges/value"][:, 0, 0], edges, rtol=1e-6), "trajectory: box per frame")
            check(g["position/value"].shape == (nf, 126, 3) and g["velocity/value"].shape == (nf, 126, 3),
                  "trajectory: position and velocity (T, N, 3)")
        u.trajectory.close()
    print("%d passed, %d failed" % (len(passes), len(failures)))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
